"""schemathesis against `/openapi.json` of a live service: no 5xx, and every answer (status,
content type, body) as the document describes it. Plan jobs are left out (each would start a
planning process); the tests of test_api_server.py cover them."""

import subprocess
import sys
from pathlib import Path

import pytest
import requests

from conftest import ServerProcess
from kb.paths import SCENES

SCHEMATHESIS = Path(sys.executable).parent / "schemathesis"
CHECKS = "not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance"


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory):
    """A service of its own (the fuzzer deletes and replaces scenes), holding scenario A."""
    import yaml

    proc = ServerProcess(tmp_path_factory.mktemp("fuzzed")).start()
    doc = yaml.safe_load((SCENES / "scenario-a.yaml").read_text())
    requests.post(f"{proc.url}/v1/scenes", json=doc, headers=proc.headers, timeout=30).raise_for_status()
    yield proc
    proc.stop()


def run_schemathesis(proc, examples: int, cwd: Path):
    return subprocess.run(
        [str(SCHEMATHESIS), "run", f"{proc.url}/openapi.json", "-H", f"Authorization: Bearer {proc.token}",
         "-n", str(examples), "--seed", "1", "-w", "1", "--exclude-path", "/v1/plans", "-c", CHECKS,
         "--request-timeout", "20"],
        capture_output=True, text=True, cwd=cwd, timeout=900)


def test_schemathesis_finds_no_server_error_or_schema_break(fuzzed, tmp_path):
    done = run_schemathesis(fuzzed, 5, tmp_path)
    assert done.returncode == 0, done.stdout[-4000:]
    assert "passed" in done.stdout


@pytest.mark.slow
def test_schemathesis_long(fuzzed, tmp_path):
    done = run_schemathesis(fuzzed, 200, tmp_path)
    assert done.returncode == 0, done.stdout[-4000:]
