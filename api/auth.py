"""The bearer token that guards every request changing stored knowledge.

There is no default token: a service started without one (`ONTOPLAN_API_TOKEN` or
`--token-file`) refuses such requests with 403 and says how to configure it. Tokens are compared
with `hmac.compare_digest`, in constant time.
"""

from __future__ import annotations

import functools
import hmac
import os
from pathlib import Path

from flask import current_app, request

from api.problems import Problem
from kb.files import open_regular_file

TOKEN_ENV = "ONTOPLAN_API_TOKEN"


#: The longest token read from a token file (its first line), in bytes.
MAX_TOKEN_BYTES = 4096


def load_token(token_file: str | Path | None = None) -> str | None:
    """The configured token: the first line of `token_file`, else `$ONTOPLAN_API_TOKEN`, else None."""
    if token_file is not None:
        with open_regular_file(token_file) as f:  # a line at most, of a regular file only
            head = f.read(MAX_TOKEN_BYTES + 1)
        line = head.split(b"\n", 1)[0]
        if len(line) > MAX_TOKEN_BYTES:
            raise ValueError(f"the token file {token_file} has a first line of more than "
                             f"{MAX_TOKEN_BYTES} bytes")
        token = line.decode("utf-8").strip()
        if not token:
            raise ValueError(f"the token file {token_file} is empty")
        return token
    return os.environ.get(TOKEN_ENV) or None


def has_token() -> bool:
    """Whether the request carries the configured bearer token."""
    configured = current_app.config.get("API_TOKEN")
    scheme, _, given = request.headers.get("Authorization", "").partition(" ")
    return bool(configured) and scheme.lower() == "bearer" and hmac.compare_digest(
        given.strip().encode("utf-8"), configured.encode("utf-8"))


def check_token() -> None:
    """Raise a Problem unless the request carries the configured bearer token."""
    configured = current_app.config.get("API_TOKEN")
    if not configured:
        raise Problem(403, "writes-disabled",
                      f"this service has no API token, so it refuses changes to stored knowledge; "
                      f"start it with {TOKEN_ENV}=<token> in its environment or with "
                      f"--token-file FILE, and send 'Authorization: Bearer <token>'")
    scheme, _, given = request.headers.get("Authorization", "").partition(" ")
    challenge = {"WWW-Authenticate": 'Bearer realm="ontoplan"'}
    if scheme.lower() != "bearer" or not given.strip():
        raise Problem(401, "token-missing", "this request changes stored knowledge and needs "
                      "'Authorization: Bearer <token>'", headers=challenge, field="Authorization")
    if not has_token():
        raise Problem(401, "token-wrong", "the bearer token is not the one this service was "
                      "started with", headers={"WWW-Authenticate": 'Bearer error="invalid_token"'},
                      field="Authorization")


def requires_token(view):
    """Decorate a view that changes stored knowledge."""

    @functools.wraps(view)
    def guarded(*args, **kwargs):
        check_token()
        return view(*args, **kwargs)

    guarded.requires_token = True  # the app checks the token before it looks at the body
    # functools.wraps kept flask-smorest's documentation (`_apidoc`); add the token to it
    doc = guarded.__dict__.setdefault("_apidoc", {}).setdefault("manual_doc", {})
    doc["security"] = [{"bearerAuth": []}]
    doc.setdefault("responses", {}).update({"401": "UNAUTHORIZED", "403": "FORBIDDEN"})
    return guarded
