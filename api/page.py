"""GET /: the service's web page, a single-page front end built on the public API only.

The page (api/static/: HTML, CSS, JavaScript modules, SVG drawing) is plain modern JavaScript
with no framework and no build step, so the files shipped in the package are exactly what the
browser runs, offline against the service that serves them. Everything it shows comes from the
same endpoints any REST client calls (api/README.md).
"""

from __future__ import annotations

from pathlib import Path

from flask import Blueprint, send_from_directory

STATIC = Path(__file__).resolve().parent / "static"
#: The page runs only its own files and talks only to the service that served it.
CONTENT_SECURITY_POLICY = ("default-src 'self'; img-src 'self' data: blob:; object-src 'none'; "
                           "base-uri 'none'; form-action 'none'; frame-ancestors 'none'")

blp = Blueprint("page", __name__)


def _send(name: str):
    """A file of the page, revalidated on every load (max_age 0) so that an upgraded service is
    never run with an older page's modules."""
    response = send_from_directory(STATIC, name, max_age=0)
    response.headers["Content-Security-Policy"] = CONTENT_SECURITY_POLICY
    return response


@blp.route("/")
def page():
    """The page; `/?scene=ID` opens that stored scene."""
    return _send("index.html")


@blp.route("/page/<path:name>")
def static_file(name):
    """The page's stylesheet, scripts and icon."""
    return _send(name)
