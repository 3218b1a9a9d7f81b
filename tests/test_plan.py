"""run_plan and `ontoplan plan`: a small push task solved and certified by replay, a tampered
trajectory refused, infeasible and bad input, and the paper's scenario B from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from kb.errors import BadInput
from kb.local import LocalKnowledgeBase
from kb.paths import SCENES
from ontoplan.cli import main
from planner_backend.certify import certify, collapse
from planner_backend.plan import run_plan
from planner_backend.render import MAX_FRAMES
from test_push_system import push_scene


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """F (p1 & F p2) in the push scene: box-1 covers p1 and must be pushed off it first."""
    out = tmp_path_factory.mktemp("push-plan")
    scene = push_scene()
    result = run_plan(scene, seed=3, time_limit=30.0, kb=LocalKnowledgeBase(), out_dir=out)
    return scene, result, out


def test_push_task_is_solved_and_certified(solved):
    scene, result, out = solved
    assert result["solved"] and result["exit_code"] == 0
    assert result["certified"]
    assert result["formula"] == "F (p1 & F p2)"
    trace = result["trace"]
    assert "p1" in trace and "p2" in trace and trace.index("p1") < trace.index("p2")
    assert result["pushes"] > 0  # p1 was under box-1
    assert result["kb_queries"] > 0 and result["path_length"] > 1.0
    for name in ("trajectory.json", "plan.png", "plan.gif"):
        assert (out / name).stat().st_size > 0
    doc = json.loads((out / "trajectory.json").read_text())
    assert len(doc["controls"]) == len(doc["steps"]) == len(doc["durations"])
    assert len(doc["robot"]) == sum(doc["steps"]) + 1 == len(doc["bodies"]["box-1"]) == len(doc["pushing"])
    # a state is reached by pushing exactly when box-1 moved on the step into it (the plan's
    # count); the poses are rounded to 1e-6, the tolerance of a move
    box = doc["bodies"]["box-1"]
    moved = [0.0] + [max(abs(a - b) for a, b in zip(box[i], box[i - 1])) for i in range(1, len(box))]
    assert not doc["pushing"][0] and sum(doc["pushing"]) == result["pushes"]
    assert all(m > 0 if pushing else m <= 2e-6 for m, pushing in zip(moved, doc["pushing"]))
    with Image.open(out / "plan.gif") as gif:
        assert 1 < gif.n_frames <= MAX_FRAMES


def test_no_solution_in_time_exits_1_and_writes_nothing(tmp_path):
    result = run_plan(push_scene(), time_limit=0.01, kb=LocalKnowledgeBase(), out_dir=tmp_path)
    assert result["exit_code"] == 1 and not result["solved"] and result["reason"] == "timeout"
    assert result["trajectory"] is None and not any(tmp_path.iterdir())


def test_replay_reproduces_and_a_tampered_trajectory_fails(solved):
    scene, result, out = solved
    doc = json.loads((out / "trajectory.json").read_text())
    controls, steps = doc["controls"], doc["steps"]
    certified, trace, states = certify(scene, controls, steps, result["formula"])
    assert certified and trace == result["trace"]
    assert [round(float(v), 6) for v in states[-1][:2]] == doc["robot"][-1][:2]

    tampered = [list(c) for c in controls]
    last = max(range(len(steps)), key=lambda i: steps[i])  # the longest segment
    tampered[last] = [-tampered[last][0], -tampered[last][1]]
    certified, trace, _ = certify(scene, tampered, steps, result["formula"])
    assert not certified


def test_certification_checks_the_original_formula(solved):
    scene, result, out = solved
    doc = json.loads((out / "trajectory.json").read_text())
    # the same motion does not satisfy a formula that forbids p2
    assert not certify(scene, doc["controls"], doc["steps"], "F p1 & G !p2")[0]


def test_infeasible_formula_exits_2_without_planning():
    scene = push_scene(bodies=[
        {"name": "w-left", "movable": False, "box": {"center": [3.1, 0.6], "size": [0.2, 1.2]}},
        {"name": "w-top", "movable": False, "box": {"center": [3.5, 1.3], "size": [1.0, 0.2]}},
    ])  # p2 walled in on the left and top, the workspace boundary on the other sides
    result = run_plan(scene, formula="F p2", kb=LocalKnowledgeBase())
    assert result["exit_code"] == 2 and not result["solved"]
    assert result["simplified"] is None and result["tree_size"] == 0


def test_bad_arguments_are_refused():
    scene = push_scene()
    with pytest.raises(BadInput, match="planner"):
        run_plan(scene, planner="prm")
    with pytest.raises(BadInput, match="time_limit"):
        run_plan(scene, time_limit=0)
    with pytest.raises(BadInput, match="formula"):
        run_plan(push_scene(formula=None))


def test_collapse():
    assert collapse(["", "", "p1", "p1", "", "p2"]) == ["", "p1", "", "p2"]


def test_cli_plan_scenario_b(tmp_path, capsys):
    code = main(["plan", str(SCENES / "scenario-b.yaml"), "--seed", "1", "--time-limit", "60",
                 "--out", str(tmp_path), "--json", "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and result["solved"] and result["certified"]
    assert result["trace"][-1] == "p4"
    for key, name in (("trajectory", "trajectory.json"), ("picture", "plan.png"), ("animation", "plan.gif")):
        assert result[key] == str(tmp_path / name) and (tmp_path / name).stat().st_size > 0


def test_cli_plan_without_out_writes_the_trajectory_alone_into_out_scene(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["plan", str(SCENES / "scenario-b.yaml"), "--seed", "1", "--json", "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and result["picture"] is None and result["animation"] is None
    assert result["trajectory"] == str(Path("out") / "scenario-b" / "trajectory.json")
    assert sorted(p.name for p in (tmp_path / "out" / "scenario-b").iterdir()) == ["trajectory.json"]
    main(["plan", str(SCENES / "scenario-b.yaml"), "--seed", "1", "--quiet"])
    text = capsys.readouterr().out
    assert "trajectory  out/scenario-b/trajectory.json" in text and "picture" not in text


def test_cli_plan_bad_input(tmp_path, capsys):
    code = main(["plan", str(SCENES / "scenario-b.yaml"), "--formula", "F (p1 &", "--json",
                 "--out", str(tmp_path)])
    assert code == 3
    assert "error" in json.loads(capsys.readouterr().out)
    assert not any(tmp_path.iterdir())
