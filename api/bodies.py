"""How the service reads what a request sends: JSON bodies within the document limits, and ids in
paths that are only ever what an id can be.

Every JSON body is read by `kb.limits.read_json` (nesting depth, number of values, digits of an
integer bounded; Python's `json` would recurse once per level and turn a long integer into an
error of `int`), whether a view reads it through flask-smorest's arguments (webargs) or through
`request.get_json()`. A body beyond a limit is a 422 naming its position; one that is not JSON
stays the 400 it was.

Scene ids and plan job ids in paths are matched by converters, documented in the OpenAPI
document as the patterns they are: a path with anything else is a 404 before any view runs (a
scene id of 300 characters used to reach the file system and fail there).
"""

from __future__ import annotations

import json

import flask_smorest
from flask.json.provider import DefaultJSONProvider
from webargs import core
from webargs.flaskparser import FlaskParser, is_json_request
from werkzeug.routing import BaseConverter

from kb.limits import MAX_NAME_LENGTH, read_json

#: A plan job's id: 12 hexadecimal digits (api/jobs.py makes them from a UUID).
JOB_ID = r"[0-9a-f]{12}"


def _text(data: bytes | str) -> str:
    if isinstance(data, str):
        return data
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:  # as webargs reports it: an invalid JSON body
        raise json.JSONDecodeError(f"Bytes decoding error : {exc.reason}", str(exc.object), exc.start) from None


class BoundedJSONProvider(DefaultJSONProvider):
    """Flask's JSON, reading bodies with `read_json`."""

    def loads(self, s, **kwargs):
        return read_json(_text(s))


class BoundedParser(FlaskParser):
    """webargs' Flask parser, reading JSON bodies with `read_json`."""

    def _raw_load_json(self, req):
        if not is_json_request(req):
            return core.missing
        return read_json(_text(req.get_data(cache=True)))


class Blueprint(flask_smorest.Blueprint):
    """flask-smorest's Blueprint with the bounded parser (its documented way to change it)."""

    ARGUMENTS_PARSER = BoundedParser()


class SceneIdConverter(BaseConverter):
    """`<scene_id:...>`: a scene's name, `[a-z0-9-]`, at most MAX_NAME_LENGTH characters."""

    regex = r"[a-z0-9-]{1,%d}" % MAX_NAME_LENGTH
    schema = {"type": "string", "pattern": "^[a-z0-9-]+$", "minLength": 1, "maxLength": MAX_NAME_LENGTH}


class JobIdConverter(BaseConverter):
    """`<job_id:...>`: a plan job's id."""

    regex = JOB_ID
    schema = {"type": "string", "pattern": f"^{JOB_ID}$"}


CONVERTERS = {"scene_id": SceneIdConverter, "job_id": JobIdConverter}


def register(app, api) -> None:
    """Install the bounded JSON reader and the path converters in `app` and its `api`."""
    app.json = BoundedJSONProvider(app)
    for name, converter in CONVERTERS.items():
        app.url_map.converters[name] = converter
        api.register_converter(converter, lambda c: dict(c.schema))
