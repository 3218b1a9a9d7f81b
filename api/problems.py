"""Errors as `application/problem+json` (RFC 9457): `type`, `title`, `status`, `detail`, plus the
field or position at fault.

Every way a request can fail ends here: a `Problem` raised by a view, a `kb.errors` exception
from the reasoning, an HTTP error of Flask/werkzeug (unknown route, wrong method, bad JSON, body
too large), a webargs validation error (the field at fault from the marshmallow messages), and,
as a last resort, any other exception (logged; a 500 that names no internals).
"""

from __future__ import annotations

import logging
from http import HTTPStatus

from flask import Response, json
from werkzeug.exceptions import HTTPException

from kb.errors import OntoplanError

PROBLEM_MIME = "application/problem+json"
log = logging.getLogger("ontoplan.api")


def problem_type(kind: str) -> str:
    """The `type` URI of one kind of problem."""
    return f"urn:ontoplan:problem:{kind}"


class Problem(Exception):
    """A failed request: raised anywhere below a view, rendered by `problem_response`."""

    def __init__(self, status: int, kind: str, detail: str, *, title: str | None = None,
                 headers: dict | None = None, **extra):
        super().__init__(detail)
        self.status = status
        self.kind = kind
        self.detail = detail
        self.title = title or HTTPStatus(status).phrase
        self.headers = headers or {}
        self.extra = {k: v for k, v in extra.items() if v is not None}

    def body(self) -> dict:
        return {"type": problem_type(self.kind), "title": self.title, "status": self.status,
                "detail": self.detail, **self.extra}


def problem_response(problem: Problem) -> Response:
    response = Response(json.dumps(problem.body()), status=problem.status, mimetype=PROBLEM_MIME)
    response.headers.update(problem.headers)
    return response


def from_ontoplan_error(exc: OntoplanError) -> Problem:
    """A `kb.errors` exception as a problem: bad input is 422 with the field (`where`), the
    position in a text and the limit it broke where it has them; an unreachable service or
    reasoning past its time limit 503 (with Retry-After)."""
    extra = {key: getattr(exc, attribute, None)
             for key, attribute in (("field", "where"), ("position", "position"), ("limit", "limit"))}
    headers = {"Retry-After": "1"} if exc.status == 503 else None
    detail = getattr(exc, "reason", None) or str(exc)
    return Problem(exc.status, exc.kind, detail, headers=headers, **extra)


def flatten_messages(messages, prefix: str = "") -> list[dict]:
    """webargs/marshmallow messages (`{"json": {"bodies": {"0": {"mass": ["..."]}}}}`) as a list
    of `{"field": "bodies[0].mass", "message": "..."}`, the location (`json`, `query`) dropped."""
    if isinstance(messages, dict):
        found = []
        for key, value in messages.items():
            key = str(key)
            if not prefix and key in ("json", "query", "form", "headers", "path", "view_args"):
                found += flatten_messages(value, "")
            elif key.isdigit():
                found += flatten_messages(value, f"{prefix}[{key}]")
            elif key == "_schema":
                found += flatten_messages(value, prefix)
            else:
                found += flatten_messages(value, f"{prefix}.{key}" if prefix else key)
        return found
    if isinstance(messages, (list, tuple)) and messages and all(isinstance(m, str) for m in messages):
        return [{"field": prefix or "body", "message": " ".join(messages)}]
    if isinstance(messages, (list, tuple)):
        return [item for m in messages for item in flatten_messages(m, prefix)]
    return [{"field": prefix or "body", "message": str(messages)}]


def from_http_exception(exc: HTTPException) -> Problem:
    """A werkzeug HTTP error (404, 405, 413, 400 for bad JSON, webargs' 422) as a problem."""
    status = exc.code or 500
    data = getattr(exc, "data", None) or {}
    messages = data.get("messages") or data.get("errors")
    headers = {}
    if status == 405:
        headers["Allow"] = exc.get_response().headers.get("Allow", "")
    if messages:
        errors = flatten_messages(messages)
        kind = "bad-json" if status == 400 else "invalid-request"
        first = errors[0]
        return Problem(status, kind, f"{first['field']}: {first['message']}", headers=headers,
                       field=first["field"], errors=errors)
    kinds = {400: "bad-request", 404: "not-found", 405: "method-not-allowed",
             413: "body-too-large", 415: "unsupported-media-type"}
    return Problem(status, kinds.get(status, "http-error"), exc.description or exc.name,
                   title=exc.name, headers=headers)


def register_error_handlers(app) -> None:
    """Make every error of `app` a problem+json response."""

    app.register_error_handler(Problem, problem_response)
    app.register_error_handler(OntoplanError, lambda exc: problem_response(from_ontoplan_error(exc)))
    app.register_error_handler(HTTPException, lambda exc: problem_response(from_http_exception(exc)))

    @app.errorhandler(Exception)
    def unexpected(exc):  # a bug of ours, never the client's input: log it, say nothing internal
        log.exception("unexpected error")
        return problem_response(Problem(500, "internal-error", "the service failed on this request; "
                                        "the error is in its log"))
