"""The web page's files as the service serves them, in-process (flaskr-style `client`): `GET /`
and `/page/...` with a strict content security policy, nothing outside api/static/, and every
file shipped as package data. The page itself is tested in a browser (test_page.py)."""

from __future__ import annotations

import shutil
import subprocess
import sys

from api.page import STATIC
from kb.paths import ROOT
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


def test_the_page_files_are_package_data(tmp_path):
    """An installed package serves the page: setuptools' build_py, which makes the content of a
    wheel, copies every file of api/static/ (pyproject's package-data globs cover them all)."""
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source)
    shutil.copytree(ROOT / "api", source / "api", ignore=shutil.ignore_patterns("__pycache__"))
    built = tmp_path / "lib"
    subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "-q", "build_py",
                    "--build-lib", str(built)], cwd=source, check=True, capture_output=True)
    shipped = {p.relative_to(built / "api" / "static") for p in (built / "api" / "static").rglob("*") if p.is_file()}
    assert shipped == {p.relative_to(STATIC) for p in STATIC.rglob("*") if p.is_file()}
    assert {"index.html", "js/main.js"} <= {str(p) for p in shipped}


def test_the_page_is_not_in_the_openapi_document(client):
    assert "/" not in client.get("/openapi.json").get_json()["paths"]  # not part of the JSON API
