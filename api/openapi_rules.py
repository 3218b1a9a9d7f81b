"""What apispec is told beyond marshmallow's fields, so that the OpenAPI document says what the
schemas check: `oneOf` for a choice of schemas, `nullable` nested schemas, object sizes,
exclusive bounds (attribute functions of its converter), and requests of several shapes (a
plugin)."""

from __future__ import annotations

from apispec import BasePlugin
from apispec.ext.marshmallow import MarshmallowPlugin
from marshmallow import fields, validate

from api.fields import Variants


def variants_property(converter, field, **kwargs) -> dict:
    """apispec attribute function: a Variants field is `oneOf` its schemas (each a component),
    those with more required fields first. Generated clients (openapi-python-client) try the
    schemas of a `oneOf` in turn and keep the first that reads the value, and a fixed body's
    schema reads a movable body too, dropping its mass and friction: a boolean (`movable`) cannot
    be OpenAPI's discriminator, and such generators do not check a boolean's `enum`."""
    if not isinstance(field, Variants):
        return {}
    schemas = sorted(field.schemas.values(), key=lambda s: -sum(f.required for f in s.fields.values()))
    return {"oneOf": [converter.resolve_nested_schema(schema) for schema in schemas]}


def nullable_nested(converter, field, ret, **kwargs) -> dict:
    """apispec attribute function: a Nested field that may be null is `allOf` its schema and
    `nullable`, OpenAPI 3.0's way to say "this schema or null". apispec writes it as `anyOf` an
    object that may be null and the schema, and generated clients read every object as the
    first, an empty model, never as the schema."""
    any_of = ret.get("anyOf")
    loose = {"type": "object", "nullable": True}
    if not isinstance(field, fields.Nested) or not field.allow_none or not any_of or loose not in any_of:
        return {}
    ret.pop("anyOf")
    return {"allOf": [schema for schema in any_of if schema != loose], "nullable": True}


def object_sizes(converter, field, ret, **kwargs) -> dict:
    """apispec attribute function: a Dict's Length is `minProperties`/`maxProperties` (apispec
    writes the string keywords `minLength`/`maxLength` for it)."""
    if not isinstance(field, fields.Dict):
        return {}
    return {name.replace("Length", "Properties"): ret.pop(name)
            for name in ("minLength", "maxLength") if name in ret}


class SchemaRules(BasePlugin):
    """apispec plugin: a schema that reads either of several shapes (its `SHAPES`, schemas, as
    EvaluateRequest reads "exactly one of scene_id and scene", which its fields cannot say) is
    documented as `oneOf` those shapes, each a component, instead of as its own fields: a client
    generated from the document then has a named, typed request for each shape."""

    def init_spec(self, spec):
        self.spec = spec

    def schema_helper(self, name, definition, **kwargs):
        schema = kwargs.get("schema")
        shapes = getattr(schema if isinstance(schema, type) else type(schema), "SHAPES", ())
        if not shapes:
            return None
        converter = next(plugin.converter for plugin in self.spec.plugins if isinstance(plugin, MarshmallowPlugin))
        definition.clear()
        return {"oneOf": [converter.resolve_nested_schema(shape) for shape in shapes]}


def exclusive_bounds(converter, field, **kwargs) -> dict:
    """apispec attribute function: OpenAPI 3.0's `exclusiveMinimum`/`exclusiveMaximum` for a
    Range that leaves its bound out (apispec writes the bound alone, as if it were allowed)."""
    found = {}
    for validator in field.validators:
        if isinstance(validator, validate.Range):
            if validator.min is not None and not validator.min_inclusive:
                found["exclusiveMinimum"] = True
            if validator.max is not None and not validator.max_inclusive:
                found["exclusiveMaximum"] = True
    return found
