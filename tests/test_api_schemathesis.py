"""schemathesis against `/openapi.json` of a live service, every operation, every check with its
defaults (tests/schemathesis.toml says which operations may refuse a schema-valid request, and
why) plus one of ours (tests/schemathesis_hooks.py): no 5xx, every answer as the document
describes it, every schema-invalid request refused, every schema-valid one accepted or refused
only for a rule the document states in words. Plan jobs are fuzzed too, on a service that
queues none (a running job makes the others 429)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import requests

from conftest import ServerProcess
from kb.paths import SCENES

SCHEMATHESIS = Path(sys.executable).parent / "schemathesis"
TESTS = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory):
    """A service of its own (the fuzzer deletes and replaces scenes), holding scenario A."""
    import yaml

    with ServerProcess(tmp_path_factory.mktemp("fuzzed"), options=("--plan-queue", "0")) as proc:
        doc = yaml.safe_load((SCENES / "scenario-a.yaml").read_text())
        stored = requests.post(f"{proc.url}/v1/scenes", json=doc, headers=proc.headers, timeout=30)
        assert stored.ok, f"{stored.status_code} {stored.text}\n{proc.log_text()[-4000:]}"
        yield proc


def run_schemathesis(proc, examples: int, cwd: Path):
    env = {**os.environ, "SCHEMATHESIS_HOOKS": "schemathesis_hooks",
           "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [str(SCHEMATHESIS), "--config-file", str(TESTS / "schemathesis.toml"), "run",
         f"{proc.url}/openapi.json", "-H", f"Authorization: Bearer {proc.token}",
         "-n", str(examples), "--seed", "1", "-w", "1", "--request-timeout", "20"],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=1800)


def test_schemathesis_finds_no_failure(fuzzed, tmp_path):
    done = run_schemathesis(fuzzed, 5, tmp_path)
    assert done.returncode == 0, done.stdout[-6000:]
    assert "passed" in done.stdout


@pytest.mark.slow
def test_schemathesis_long(fuzzed, tmp_path):
    done = run_schemathesis(fuzzed, 200, tmp_path)
    assert done.returncode == 0, done.stdout[-6000:]
