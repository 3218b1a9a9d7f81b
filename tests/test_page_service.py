"""The web page's files as the service serves them, in-process (flaskr-style `client`): `GET /`
and `/page/...` with a strict content security policy, nothing outside api/static/ (that a wheel
ships them: test_packaging.py). The page itself is tested in a browser (test_page.py)."""

from __future__ import annotations

from api.page import STATIC
from test_api import problem


def test_the_page_and_its_files_are_served_with_a_strict_policy(client):
    page = client.get("/")
    assert page.status_code == 200 and page.mimetype == "text/html"
    assert b'<script type="module" src="page/js/main.js">' in page.data
    assert "default-src 'self'" in page.headers["Content-Security-Policy"]
    assert "no-cache" in page.headers["Cache-Control"]  # revalidated: an upgraded service serves its own page
    for name, mimetype in (("js/main.js", "text/javascript"), ("style.css", "text/css"),
                           ("favicon.svg", "image/svg+xml")):
        served = client.get(f"/page/{name}")
        assert served.status_code == 200 and served.mimetype == mimetype
        assert served.data == (STATIC / name).read_bytes()
    assert problem(client.get("/page/js/nothing.js"), 404)
    assert problem(client.get("/page/..%2fapp.py"), 404)  # nothing outside api/static/


def test_the_page_is_not_in_the_openapi_document(client):
    assert "/" not in client.get("/openapi.json").get_json()["paths"]  # not part of the JSON API
