"""A planner without the knowledge stack: `plan`, `execute` and `bench` with `--kb-url` ask the
service for everything the rule base knows (normal forms included), in processes that cannot
import pyswip, rdflib, owlready2 nor the service's Flask (tests/conftest.py's
`without_knowledge_stack`), and plan exactly as in-process; pyproject.toml's extra `planner`
installs none of them."""

from __future__ import annotations

import json
import re
import subprocess
import tomllib

import pytest
import requests

from conftest import ONTOPLAN, TOKEN
from kb.paths import ROOT, SCENES

#: What must agree between an in-process plan and a remote one of the same seed.
SAME = ("solved", "formula", "simplified", "trace", "certified", "pushes", "path_length", "kb_queries",
        "tree_size", "iterations", "robustness")


def requirement_names(requirements) -> set[str]:
    return {re.match(r"[A-Za-z0-9_.-]+", r).group().lower() for r in requirements}


def test_the_planner_extra_installs_no_knowledge_stack():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    planner = requirement_names(project["dependencies"]) | requirement_names(extras["planner"])
    assert {"ompl", "pybullet"} <= planner
    assert not planner & {"pyswip", "rdflib", "owlready2", "flask"}
    assert {"pyswip", "rdflib", "owlready2"} <= requirement_names(extras["knowledge"])


def ontoplan(*arguments, env=None, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([str(ONTOPLAN), *arguments, "--json"], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=ROOT)


def refused_nothing(log) -> list[str]:
    """The report lines of the watched processes; each must have tried no refused import and
    mapped no SWI-Prolog."""
    lines = log.read_text().splitlines()
    assert lines, "no watched process reported"
    assert all(line.endswith("refused=[] swipl=False") for line in lines), lines
    return lines


def test_a_plan_through_the_service_needs_no_knowledge_stack_and_equals_the_in_process_one(
        server, without_knowledge_stack, tmp_path):
    env, log = without_knowledge_stack
    env["ONTOPLAN_API_TOKEN"] = TOKEN
    scene = str(SCENES / "scenario-b.yaml")
    common = ("--seed", "2", "--quiet", "--robustness", "3")
    remote = ontoplan("plan", scene, *common, "--kb-url", server.url, "--out", str(tmp_path / "remote"), env=env)
    assert remote.returncode == 0, remote.stderr
    refused_nothing(log)
    local = ontoplan("plan", scene, *common, "--out", str(tmp_path / "local"))
    assert local.returncode == 0, local.stderr
    remote_plan, local_plan = json.loads(remote.stdout), json.loads(local.stdout)
    assert remote_plan["certified"] and remote_plan["robustness"]["worlds"] == 3
    assert {k: remote_plan[k] for k in SAME} == {k: local_plan[k] for k in SAME}
    trajectories = [json.loads((tmp_path / where / "trajectory.json").read_text()) for where in ("remote", "local")]
    assert trajectories[0] == trajectories[1]


def test_the_same_process_without_a_service_cannot_plan(without_knowledge_stack):
    """The watch is real: planning in-process needs pyswip, which the process cannot import."""
    env, log = without_knowledge_stack
    done = ontoplan("plan", str(SCENES / "scenario-b.yaml"), "--quiet", "--time-limit", "5", env=env)
    assert done.returncode != 0
    assert "pyswip" in log.read_text()


def test_execute_and_bench_through_the_service_need_no_knowledge_stack(server, without_knowledge_stack, tmp_path):
    env, log = without_knowledge_stack
    env["ONTOPLAN_API_TOKEN"] = TOKEN
    scene = str(SCENES / "scenario-b.yaml")
    executed = ontoplan("execute", scene, "--kb-url", server.url, "--worlds", "1", "--seed", "1",
                        "--time-limit", "20", "--quiet", env=env)
    assert executed.returncode in (0, 1), executed.stderr
    execution = json.loads(executed.stdout)
    assert execution["plan"]["certified"] and execution["worlds"] == 1
    bench = ontoplan("bench", scene, "--kb-url", server.url, "--runs", "1", "--workers", "1",
                     "--configs", "knowledge", "--out", str(tmp_path / "bench"), env=env)
    assert bench.returncode == 0, bench.stderr
    (result,) = json.loads(bench.stdout)["results"]
    assert result["solved"] == 1 and result["certified"] == 1 and result["crashed"] == 0
    assert len(refused_nothing(log)) >= 3  # execute, bench and bench's run process


def test_normal_forms_come_from_the_service(server):
    """POST /v1/normal-form: the AST the planner builds its automata from, as kb.ltl has it."""
    from kb import ltl

    formula = "F (p1 & F p2) & !(p3 | X p4)"
    answer = requests.post(f"{server.url}/v1/normal-form", json={"formula": formula}, timeout=10)
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert body["formula"] == ltl.to_text(ltl.normalize(formula))
    assert json.loads(json.dumps(ltl.normalize(formula))) == body["ast"]


@pytest.mark.parametrize("body, position", [
    ({"formula": "F (p1 & F p9)", "propositions": ["p1", "p2"]}, 10),
    ({"formula": "G F p1"}, 0),
    ({"formula": "F (p1"}, 5),
])
def test_a_normal_form_refused_names_the_position(server, body, position):
    answer = requests.post(f"{server.url}/v1/normal-form", json=body, timeout=10)
    assert answer.status_code == 422
    assert answer.headers["Content-Type"].startswith("application/problem+json")
    assert answer.json()["position"] == position


def test_the_remote_knowledge_base_reads_normal_forms_as_the_local_one(server):
    from kb.local import LocalKnowledgeBase
    from kb.remote import RemoteKnowledgeBase

    remote = RemoteKnowledgeBase(server.url, token=TOKEN)
    for formula in ("F (p1 & F (p2 & F (p3 | p4)))", "G !p3 & (p1 U p2)", "X X p1 | true"):
        assert remote.normal_form(formula) == LocalKnowledgeBase().normal_form(formula)
    asked = remote.query_count
    remote.normal_form("G !p3 & (p1 U p2)")
    assert remote.query_count == asked  # remembered: a formula's normal form never changes
