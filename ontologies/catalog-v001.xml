<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">
    <uri id="ontoplan formulate" name="http://www.ontoplan.org/ontology/ontoplan.owl" uri="ontoplan.owl"/>
    <uri id="ontoplan-dul" name="http://www.ontoplan.org/ontology/ontoplan-dul.owl" uri="ontoplan-dul.owl"/>
</catalog>
