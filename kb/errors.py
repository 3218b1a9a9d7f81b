"""Errors shared by every layer; each maps to one CLI exit code and one HTTP status."""


class OntoplanError(Exception):
    """Base class. `exit_code` is the CLI's, `status` the HTTP service's."""

    exit_code = 1
    status = 500
    kind = "error"

    def to_dict(self):
        return {"type": self.kind, "message": str(self)}


class BadInput(OntoplanError):
    """Input that breaks the contract: exit 3, HTTP 400/422. `where` names the field or position."""

    exit_code = 3
    status = 422
    kind = "bad-input"

    def __init__(self, message, where=None):
        super().__init__(f"{where}: {message}" if where else message)
        self.where = where
        self.reason = message

    def to_dict(self):
        d = super().to_dict()
        if self.where is not None:
            d["where"] = self.where
        return d


class SceneError(BadInput):
    """A scene file that breaks the schema; `where` is the field path, e.g. `bodies[2].mass`."""

    kind = "bad-scene"


class FormulaError(BadInput):
    """An LTL formula that does not parse or is not supported; `position` is a 0-based offset."""

    kind = "bad-formula"

    def __init__(self, message, position=None, formula=None):
        super().__init__(message, None if position is None else f"position {position}")
        if position is not None and f"position {position}" in message:
            self.args = (message,)  # the message names the position already: say it once
        self.position = position
        self.formula = formula

    def to_dict(self):
        d = super().to_dict()
        if self.position is not None:
            d["position"] = self.position
        return d


class OntologyError(BadInput):
    """An OWL file that does not parse or does not describe a scene of the project's ontology."""

    kind = "bad-ontology"


class ServiceUnavailable(OntoplanError):
    """The HTTP knowledge service could not be reached or did not answer in time: exit 4."""

    exit_code = 4
    status = 503
    kind = "service-unavailable"
