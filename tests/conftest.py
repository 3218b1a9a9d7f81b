"""Fixtures for the knowledge service: flaskr-style `app`/`client` for fast in-process tests, and
`server`, a real `ontoplan serve` process on a free loopback port with a temporary data
directory and a token, for tests that talk HTTP to it."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import requests

from kb.paths import SCENES

TOKEN = "test-token-5f1c"
#: Where tests/test_prolog.py leaves each plunit suite's closing line, for the run's summary.
PLUNIT_REPORTS = pytest.StashKey[list]()
ONTOPLAN = Path(sys.executable).parent / "ontoplan"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ServerProcess:
    """`ontoplan serve` in a subprocess (with `options` of its command line); `url`, `token`,
    `headers` (the bearer token). As a context manager: started on entry, stopped on exit."""

    def __init__(self, data_dir: Path, token: str | None = TOKEN, options: tuple[str, ...] = ()):
        self.data_dir = data_dir
        self.token = token
        self.options = options
        self.headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.process = None
        self.url = None

    def start(self) -> "ServerProcess":
        port = free_port()
        env = {k: v for k, v in os.environ.items() if k != "ONTOPLAN_API_TOKEN"}
        if self.token:
            env["ONTOPLAN_API_TOKEN"] = self.token
        self.url = f"http://127.0.0.1:{port}"
        self.log_path = self.data_dir / f"serve-{port}.log"
        self.log = open(self.log_path, "wb")
        self.process = subprocess.Popen(
            [str(ONTOPLAN), "serve", "--port", str(port), "--data-dir", str(self.data_dir), *self.options],
            env=env, stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"ontoplan serve exited: {self.log_text()}")
            try:
                if requests.get(f"{self.url}/health", timeout=2).status_code == 200:
                    return self
            except (requests.ConnectionError, requests.Timeout):  # not listening, or slow to start
                pass
            time.sleep(0.2)
        self.stop()
        raise RuntimeError("ontoplan serve did not answer /health within 60 s")

    def log_text(self) -> str:
        """What the server wrote so far (stdout and stderr): for a failing test's message."""
        self.log.flush()
        return self.log_path.read_text(errors="replace")

    def __enter__(self) -> "ServerProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    """One live service for the session, with a token."""
    with ServerProcess(tmp_path_factory.mktemp("serve")) as proc:
        yield proc


#: A `sitecustomize` that refuses to import the modules of the knowledge stack (REFUSED), and
#: at exit appends to the file `$ONTOPLAN_TEST_IMPORT_LOG` every import it refused and whether
#: SWI-Prolog's library was mapped: a process that must not need them, watched from inside.
_REFUSING_SITE = """
import atexit, os, sys

REFUSED = {refused!r}
attempts = []


class RefuseKnowledgeStack:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in REFUSED:
            attempts.append(name)
            raise ImportError(f"{{name}} is not installed here (a planner-only install)", name=name)
        return None


sys.meta_path.insert(0, RefuseKnowledgeStack())


@atexit.register
def report():
    with open("/proc/self/maps") as maps:
        swipl = "libswipl" in maps.read()
    with open(os.environ["ONTOPLAN_TEST_IMPORT_LOG"], "a") as log:
        log.write(f"{{os.getpid()}} refused={{sorted(set(attempts))}} swipl={{swipl}}\\n")
"""


def knowledge_stack_modules() -> set[str]:
    """The top-level modules of the distributions of pyproject.toml's extra `knowledge` (the rule
    base and the service), which a planner-only install lacks."""
    import importlib.metadata
    import re
    import tomllib

    from kb.paths import ROOT

    def norm(name):
        return re.sub(r"[-_.]+", "-", name).lower()

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["knowledge"]
    wanted = {norm(re.match(r"[A-Za-z0-9_.-]+", requirement).group()) for requirement in extra}
    return {module for module, dists in importlib.metadata.packages_distributions().items()
            if any(norm(d) in wanted for d in dists)}


def refusing_environment(folder: Path) -> tuple[dict, Path]:
    """`(env, log)`: an environment whose Python processes (and their children) cannot import the
    knowledge stack, and the file where each of them reports at exit what it tried (its files in
    `folder`)."""
    site = folder / "refusing-site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(_REFUSING_SITE.format(refused=sorted(knowledge_stack_modules())))
    log = folder / "imports.log"
    log.write_text("")
    return dict(os.environ, PYTHONPATH=str(site), ONTOPLAN_TEST_IMPORT_LOG=str(log)), log


@pytest.fixture
def without_knowledge_stack(tmp_path):
    """`refusing_environment` for one test."""
    return refusing_environment(tmp_path)


@pytest.fixture(scope="session")
def scene_doc():
    """Scenario A as a contract document."""
    import yaml

    return yaml.safe_load((SCENES / "scenario-a.yaml").read_text())


@pytest.fixture
def app(tmp_path):
    from api.app import create_app

    return create_app({"TESTING": True, "DATA_DIR": str(tmp_path), "API_TOKEN": TOKEN})


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def auth():
    return {"Authorization": f"Bearer {TOKEN}"}


def pytest_terminal_summary(terminalreporter, config):
    """Show the plunit suites' results (run by tests/test_prolog.py) at the end of every run."""
    reports = config.stash.get(PLUNIT_REPORTS, [])
    if reports:
        terminalreporter.section("plunit")
        for suite, line in reports:
            terminalreporter.line(f"{suite:28} {line}")
