"""The fields of the service's schemas (api/schemas.py and the blueprints' own): JSON numbers,
integers and booleans that are nothing else, names matched whole, vectors read in one pass, a
choice of schemas by the value of a field, nested values read in one pass when plainly valid,
and the base of every answer schema."""

from __future__ import annotations

import marshmallow as ma
from marshmallow import fields, validate

from kb.limits import MAX_FORMULA_LENGTH, MAX_MAGNITUDE, MAX_NAME_LENGTH
from kb.scene import CONTROL_CHARACTERS, LTL_KEYWORDS
from kb.state import finite_number

SCENE_ID = r"^[a-z0-9-]+$"
#: A contact's name: any text but control characters (kb.scene.CONTROL_RE).
CONTACT_NAME = f"^[^{CONTROL_CHARACTERS}]*$"
#: A region's name: an LTL proposition, not one of the keywords.
REGION_NAME = r"^(?!(%s)$)[a-z_][a-z0-9_]*$" % "|".join(sorted(LTL_KEYWORDS))


class StrictFloat(fields.Float):
    """A JSON number and nothing else: Float also took numbers written as strings ("0.1")."""

    def _validated(self, value):
        if type(value) not in (int, float):
            raise self.make_error("invalid", input=value)
        return super()._validated(value)


def number(**kw):
    """A number field of a request: a finite JSON number (not a string, not true or false)."""
    return StrictFloat(allow_nan=False, **kw)


def integer(**kw):
    """An integer field of a request: a JSON integer (not 1.5, not "3", not true or false)."""
    return fields.Integer(strict=True, **kw)


class WholeMatch(validate.Regexp):
    """validate.Regexp of the whole value: it calls `re.match`, whose `$` also matches before a
    final newline, so `"box-1\n"` passed for a name. The pattern in the OpenAPI document keeps
    its `^...$`, which means the whole value there (ECMA-262)."""

    def __call__(self, value):
        if self.regex.fullmatch(value) is None:
            raise ma.ValidationError(self._format_error(value))
        return value


def scene_number(*, low=-MAX_MAGNITUDE, low_inclusive=True, **kw):
    """A number of a scene document: finite, at most MAX_MAGNITUDE in size, at least `low`."""
    return number(validate=validate.Range(min=low, max=MAX_MAGNITUDE, min_inclusive=low_inclusive), **kw)


def positive(**kw):
    return scene_number(low=0, low_inclusive=False, **kw)


def scene_name(pattern: str = SCENE_ID, **kw):
    """A name (of a scene, a body, a region): the whole value matches `pattern`, within the
    length of a name."""
    return fields.String(validate=[WholeMatch(pattern), validate.Length(min=1, max=MAX_NAME_LENGTH)], **kw)


def formula_text(**kw):
    return fields.String(validate=validate.Length(min=1, max=MAX_FORMULA_LENGTH), **kw)


class StrictBoolean(fields.Boolean):
    """JSON's true or false and nothing else: Boolean(truthy={True}, falsy={False}) also took 1
    and 0, which equal True and False in a set."""

    def _deserialize(self, value, attr, data, **kwargs):
        if type(value) is not bool:
            raise self.make_error("invalid", input=value)
        return value


class Vector(fields.List):
    """A list of `n` finite numbers (a pose, a point, a size), at most `bound` in size when one is
    given, documented as the list of numbers it is and read in one pass: a Float field per item
    made up most of the time of reading a planner's request, which holds a few poses per contact
    check."""

    def __init__(self, n: int, bound: float | None = None, **kw):
        item = number() if bound is None else scene_number(low=-bound)
        super().__init__(item, validate=validate.Length(equal=n), **kw)
        self.bound = bound

    def _deserialize(self, value, attr, data, **kwargs):
        if not isinstance(value, list):
            raise self.make_error("invalid")
        numbers, errors = finite_numbers(value, self.bound)
        if errors:
            raise ma.ValidationError(errors, valid_data=numbers)
        return numbers


def finite_numbers(items: list, bound: float | None = None) -> tuple[list[float], dict[int, list[str]]]:
    """The finite numbers among `items` (at most `bound` in size) as floats, and the messages of
    the other positions."""
    numbers, errors = [], {}
    for i, item in enumerate(items):
        number_ = finite_number(item)
        if number_ is None:
            errors[i] = ["Not a valid finite number."]
        elif bound is not None and abs(number_) > bound:
            errors[i] = [f"Must be greater than or equal to {-bound} and less than or equal to {bound}."]
        else:
            numbers.append(number_)
    return numbers, errors


class Variants(fields.Field):
    """One of several schemas, chosen by the value of one of its fields (a body's `movable`, a
    robot's `model`), documented as `oneOf` those schemas: what the fields of a fixed body and of
    a movable one, of a sphere and of a car, must be differs, and one schema could only say the
    fields they share."""

    def __init__(self, key: str, schemas: dict, **kw):
        super().__init__(**kw)
        self.key = key
        self.schemas = {choice: schema() for choice, schema in schemas.items()}

    def _deserialize(self, value, attr, data, **kwargs):
        if not isinstance(value, dict):
            raise ma.ValidationError("Not a valid mapping type.")
        choice = value.get(self.key)
        schema = next((s for c, s in self.schemas.items() if type(c) is type(choice) and c == choice), None)
        if schema is None:
            known = ", ".join(str(c).lower() if isinstance(c, bool) else c for c in self.schemas)
            raise ma.ValidationError({self.key: [f"Must be one of: {known}."]})
        return schema.load(value)


class Quick(fields.Nested):
    """`Nested(schema)`, documented as that schema, whose well-formed values are read by `quick`
    in one pass: a planner sends thousands of states, and marshmallow's load of the nested
    schemas was a large share of the service's time per question. `quick(value)` returns what the
    schema's load would, or None for anything it does not recognise as plainly valid; that goes
    to the schema, which gives the messages. So `quick` may only accept less than the schema."""

    def __init__(self, schema, quick, **kw):
        super().__init__(schema, **kw)
        self.quick = quick

    def _deserialize(self, value, attr, data, partial=None, **kwargs):
        found = self.quick(value)
        if found is not None:
            return found
        return super()._deserialize(value, attr, data, partial=partial, **kwargs)


class Answer(ma.Schema):
    """An answer schema: unknown fields are allowed (and documented as allowed)."""

    class Meta:
        unknown = ma.INCLUDE
