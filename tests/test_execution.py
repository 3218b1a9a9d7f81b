"""Execution under model error: the seeded sampler of true worlds, and the closed-loop executor
(zero error is the plan's replay, a 10 % world that open-loop fails and closed-loop does, re-planning
from the trace so far, a box too heavy ends with a reason), in the push scene with the real rule
base and physics."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest
import shapely

from kb.errors import BadInput
from kb.local import LocalKnowledgeBase
from kb.scene import GRAVITY, scene_from_dict
from kb.planar import RegionLetters
from planner_backend.certify import accepts, certify, collapse
from planner_backend.execution.executor import Executor
from planner_backend.execution.worlds import Plan, open_loop_succeeds, robustness
from planner_backend.execution.model_error import ErrorModel, TrueWorld, sample_world, sample_worlds
from planner_backend.plan import solve_plan
from planner_backend.bench.scenegen import family_scene
from test_push_system import push_scene

TEN_PERCENT = ErrorModel(mass=0.1, friction=0.1, pose=0.02, actuation=0.1)


@pytest.fixture(scope="module")
def kb():
    return LocalKnowledgeBase()


@pytest.fixture(scope="module")
def planned(kb):
    """F (p1 & F p2) in the push scene (box-1 covers p1), planned once."""
    scene = push_scene()
    solution = solve_plan(scene, seed=2, time_limit=30.0, kb=kb)
    assert solution.plan["solved"] and solution.plan["certified"]
    result = solution.result
    return scene, Plan(solution.plan["formula"], result.controls, result.steps, solution.states)


@pytest.fixture()
def executor(planned, kb):
    scene, plan = planned
    executor = Executor(scene, plan.formula, kb, seed=2, time_limit=30.0)
    yield executor
    executor.close()


def true_replay(world, controls) -> list:
    """The states of `controls` applied one step each in a fresh physics of `world`."""
    system = world.physics()
    try:
        states = [system.start()]
        for control in controls:
            outcome = system.world.step(states[-1], control, system.substeps)
            assert not outcome.fixed_contact
            states.append(outcome.snapshot)
        return states
    finally:
        system.close()


# --- the sampler -----------------------------------------------------------------------------


def test_sampler_is_seeded_and_reproducible():
    scene = push_scene()
    worlds = sample_worlds(scene, TEN_PERCENT, 4, seed=7)
    again = sample_worlds(scene, TEN_PERCENT, 6, seed=7)
    assert [w.scene for w in worlds] == [w.scene for w in again[:4]]  # world k whatever the count
    assert [w.deviation for w in worlds] == [w.deviation for w in again[:4]]
    assert worlds[0].deviation != worlds[1].deviation
    assert sample_world(scene, TEN_PERCENT, 8, 0).deviation != worlds[0].deviation
    nominal = scene.body("box-1")
    for world in worlds:
        box = world.scene.body("box-1")
        assert 0.9 <= box.mass / nominal.mass <= 1.1 and 0.9 <= box.friction / nominal.friction <= 1.1
        assert box.mass != nominal.mass and 0.9 <= world.force_scale <= 1.1
        assert np.hypot(*np.subtract(box.box.center, nominal.box.center)) <= 0.02 + 1e-12
        assert np.hypot(*np.subtract(world.scene.robot.start[:2], scene.robot.start[:2])) <= 0.02 + 1e-12
        assert world.scene.body("post") == scene.body("post") and world.scene.regions == scene.regions
    zero = sample_world(scene, ErrorModel(), 7, 0)
    assert zero.scene == scene and zero.force_scale == 1.0


def test_shifted_bodies_stay_out_of_the_walls():
    """In the `flush` family boxes lie flush against the wall: a pose error may slide them along
    it, never into it, and the robot starts clear of every body."""
    scene = scene_from_dict(family_scene("flush", 1))
    fixed = [b.box.footprint() for b in scene.bodies if not b.movable]
    for world in sample_worlds(scene, ErrorModel(pose=0.05), 10, seed=3):
        shapes = [b.box.footprint() for b in world.scene.movable_bodies]
        for shape in shapes:
            assert all(shape.intersection(f).area < 1e-8 for f in fixed)
        robot = shapely.Point(world.scene.robot.start[:2]).buffer(scene.robot.radius)
        assert all(robot.intersection(shape).area < 1e-8 for shape in shapes)
    moved = [w.deviation["bodies"]["box-1"]["shift"] for w in sample_worlds(scene, ErrorModel(pose=0.05), 10, 3)]
    assert any(np.hypot(*shift) > 0.01 for shift in moved)


def test_error_model_refuses_bad_values_by_name():
    with pytest.raises(BadInput, match="--model-error"):
        ErrorModel.checked(mass=1.5, names={"mass": "--model-error"})
    with pytest.raises(BadInput, match="pose"):
        ErrorModel.checked(pose=-0.1)
    with pytest.raises(BadInput, match="actuation"):
        ErrorModel.checked(actuation=float("nan"))


# --- the executor ----------------------------------------------------------------------------


def test_zero_error_execution_is_the_plans_replay(planned, executor):
    scene, plan = planned
    world = sample_world(scene, ErrorModel(), 0, 0)
    execution = executor.run(world, plan.reference())
    certified, trace, states = certify(scene, plan.controls, plan.steps, plan.formula)
    assert execution.succeeded and certified
    assert execution.replans == execution.reanchors == 0
    assert np.array_equal(np.asarray(execution.states), np.asarray(states))  # float for float
    assert execution.trace == trace and len(execution.controls) == sum(plan.steps)


def test_a_ten_percent_world_open_loop_fails_and_closed_loop_succeeds(planned, executor):
    scene, plan = planned
    worlds = sample_worlds(scene, TEN_PERCENT, 5, seed=0)
    blind = []
    for world in worlds:
        system = world.physics()
        blind.append(open_loop_succeeds(world, plan, system))
        system.close()
    assert not all(blind)  # the plan alone does not survive 10 %
    world = worlds[blind.index(False)]
    execution = executor.run(world, plan.reference())
    assert execution.succeeded and execution.reason == "accepted"
    # the record is the true world's: its controls replayed there give its states, whose trace
    # satisfies φ
    states = true_replay(world, execution.controls)
    assert np.array_equal(np.asarray(states), np.asarray(execution.states))
    trace = collapse(RegionLetters(scene.regions).of([s[:2] for s in states]))
    assert trace == execution.trace and accepts(plan.formula, scene, trace)


def test_robustness_counts_the_worlds_that_accept_the_plan_open_loop(planned):
    scene, plan = planned
    report = robustness(scene, plan, TEN_PERCENT, 5, seed=0)
    accepted = 0
    for world in sample_worlds(scene, TEN_PERCENT, 5, seed=0):
        accepted += certify(world.scene, plan.controls, plan.steps, plan.formula,
                            system=world.physics())[0]
    assert report["worlds"] == 5 and report["accepted"] == accepted < 5
    assert report["fraction"] == accepted / 5
    assert robustness(scene, plan, ErrorModel(), 2)["accepted"] == 2


def test_planning_goes_on_from_the_trace_so_far(kb):
    """With p1 already visited, the rest of F (p1 & F p2) is F p2: a plan that never enters p1
    (under box-1) satisfies φ after the prefix, and not without it."""
    scene = push_scene()
    solution = solve_plan(scene, seed=1, time_limit=30.0, kb=kb, trace_prefix=["", "p1", ""])
    plan = solution.plan
    assert plan["solved"] and plan["certified"] and "p1" not in plan["trace"] and plan["trace"][-1] == "p2"
    assert not certify(scene, solution.result.controls, solution.result.steps, plan["formula"])[0]


def test_execution_replans_from_the_trace_so_far(planned, executor):
    """A plan cut short a second after p1: the executor re-plans the rest (F p2) from where it
    stands."""
    scene, plan = planned
    reference = plan.reference()
    letters = RegionLetters(scene.regions).of([s[:2] for s in reference.states])
    cut = letters.index("p1") + 10
    short = dataclasses.replace(reference, controls=reference.controls[:cut], states=reference.states[:cut + 1],
                                planned=cut).with_tail()
    world = sample_world(scene, ErrorModel(), 0, 0)
    execution = executor.run(world, short)
    assert execution.succeeded and execution.replans == 1
    assert execution.events[0]["replan"] == "the plan ended before the task was done"
    step = execution.events[0]["step"]
    assert step >= cut
    assert collapse(RegionLetters(scene.regions).of([s[:2] for s in execution.states[step:]])) == ["", "p2"]


def test_a_box_too_heavy_ends_with_the_reason(planned, executor, kb):
    """box-1 three times as heavy: μ·m·g = 14.7 N against the robot's 10 N. The executor finds it
    does not move under full force, and the rule base, told so, finds φ infeasible."""
    scene, plan = planned
    heavy = dataclasses.replace(scene, bodies=tuple(dataclasses.replace(b, mass=3 * b.mass) if b.movable else b
                                                    for b in scene.bodies))
    assert heavy.body("box-1").friction * heavy.body("box-1").mass * GRAVITY > scene.robot.max_force
    assert not kb.evaluate(kb.load(heavy))["feasible"]  # the truth, as the rule base sees it
    execution = executor.run(TrueWorld(0, 0, heavy, 1.0, {}), plan.reference())
    assert not execution.succeeded and execution.reason == "infeasible"
    assert "box-1 did not move under the robot's full force" in execution.detail
    assert "p1 blocked-by-immovable" in execution.detail
    assert execution.replans == 1 and execution.steps < 2 * sum(plan.steps)


# --- the command line ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    import yaml

    path = tmp_path_factory.mktemp("execute") / "push.yaml"
    path.write_text(yaml.safe_dump(push_scene().to_dict()))
    return path


def test_cli_execute_reports_every_world(scene_file, capsys):
    from ontoplan.cli import main

    code = main(["execute", str(scene_file), "--seed", "2", "--worlds", "3", "--json"])
    out, err = capsys.readouterr()
    result = json.loads(out)
    records = result["records"]
    assert result["plan"]["solved"] and result["worlds"] == len(records) == 3
    assert result["succeeded"] == sum(r["succeeded"] for r in records)
    assert result["open_loop_succeeded"] == sum(r["open_loop_succeeded"] for r in records)
    assert code == (0 if result["succeeded"] == 3 else 1)
    assert result["replans"]["max"] == max(r["replans"] for r in records)
    assert result["time_median"] > result["planning_time"] == result["plan"]["planning_time"]
    assert result["model_error"] == {"mass": 0.1, "friction": 0.1, "pose": 0.02, "actuation": 0.1}
    assert [r["world"] for r in records] == [0, 1, 2]
    assert records[1]["deviation"] == sample_world(push_scene(), TEN_PERCENT, 2, 1).deviation
    assert "world 3/3:" in err  # the progress display
    assert result["knowledge"] is True and result["plan"]["knowledge"] is True


def test_cli_execute_without_knowledge_plans_and_replans_without_it(scene_file, capsys, monkeypatch):
    """`execute --no-knowledge` is the paper's planner throughout: the plan and every re-plan of
    a world are made without instantiated knowledge."""
    from ontoplan.cli import main
    from planner_backend import plan as planning

    asked = []
    solve = planning.solve_plan
    monkeypatch.setattr(planning, "solve_plan", lambda *a, **kw: asked.append(kw["knowledge"]) or solve(*a, **kw))
    code = main(["execute", str(scene_file), "--seed", "2", "--worlds", "3", "--no-knowledge",
                 "--model-error", "0.3", "--json"])
    result = json.loads(capsys.readouterr()[0])
    assert result["knowledge"] is False and result["plan"]["knowledge"] is False
    assert result["plan"]["solved"] and result["worlds"] == 3
    assert code == (0 if result["succeeded"] == 3 else 1)
    assert asked and set(asked) == {False}


def test_cli_plan_robustness_then_execute_the_plan_file(scene_file, tmp_path, capsys):
    from ontoplan.cli import main

    assert main(["plan", str(scene_file), "--seed", "2", "--out", str(tmp_path), "--json", "--quiet"]) == 0
    assert "robustness" not in json.loads(capsys.readouterr().out)  # only when asked for
    assert main(["plan", str(scene_file), "--seed", "2", "--out", str(tmp_path), "--json", "--quiet",
                 "--robustness", "4", "--model-error", "0.05", "--pose-error", "0.01"]) == 0
    robust = json.loads(capsys.readouterr().out)["robustness"]
    assert robust["worlds"] == 4 and robust["fraction"] == robust["accepted"] / 4
    assert robust["model_error"] == {"mass": 0.05, "friction": 0.05, "pose": 0.01, "actuation": 0.05}
    code = main(["execute", str(scene_file), "--plan", str(tmp_path / "trajectory.json"), "--worlds", "2",
                 "--actuation-error", "0", "--quiet"])
    line = capsys.readouterr().out.strip()
    assert code in (0, 1) and "\n" not in line
    assert re.fullmatch(r"closed loop [0-2]/2 worlds succeeded, open loop [0-2]/2 \(±10 % mass, ±10 % "
                        r"friction, 2 cm poses\); re-plans median \d+, max \d+; time median [\d.]+ s", line), line


def test_cli_execute_bad_input_names_the_option(scene_file, tmp_path, capsys):
    from kb.paths import SCENES
    from ontoplan.cli import main

    cases = [(["--model-error", "2"], "--model-error"), (["--pose-error", "-1"], "--pose-error"),
             (["--worlds", "0"], "--worlds"), (["--plan", str(tmp_path / "none.json")], "--plan"),
             (["--plan", str(SCENES / "scenario-b.yaml")], "--plan")]
    for options, where in cases:
        assert main(["execute", str(scene_file), "--json", "--quiet", *options]) == 3
        assert json.loads(capsys.readouterr().out)["error"]["where"] == where
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"scene": "scenario-b", "formula": "F p1", "controls": [[1, 0]], "steps": [1]}))
    assert main(["execute", str(scene_file), "--json", "--plan", str(other)]) == 3
    assert json.loads(capsys.readouterr().out)["error"]["where"] == "--plan.scene"
    assert main(["execute", str(SCENES / "car-ltl-demo.yaml"), "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["error"]["where"] == "SCENE"
    out = tmp_path / "not-written"
    assert main(["plan", str(scene_file), "--robustness", "0", "--out", str(out), "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["error"]["where"] == "--robustness" and not out.exists()
