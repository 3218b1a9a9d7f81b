"""The tree planner of Algorithm 3 over the car: it solves a sequence task around a wall, its
answer replays, its trace satisfies the formula, and it is a function of its seed."""

import pytest
from shapely.geometry import Point

import planner_backend.search.ltl_planner as ltl_planner
from kb.ltl import normalize, satisfies
from kb.scene import scene_from_dict
from planner_backend.search.automaton import build_automaton
from planner_backend.robots.car import CarSystem
from planner_backend.search.decomposition import TriangularDecomposition
from planner_backend.search.ltl_planner import LTLPlanner

SEQUENCE = "F (p1 & F p2)"


def wall_problem(formula=SEQUENCE, start=(0.5, 2.5, 0.0), enclose_p2=False):
    """A 3 x 3 workspace cut by a wall from the bottom up to y = 2.2: p1 left of it, p2 right of
    it, both low, so the car must go over the top. `enclose_p2` walls p2 in."""
    bodies = [{"name": "wall", "movable": False, "box": {"center": [1.5, 1.1], "size": [0.2, 2.2]}}]
    if enclose_p2:
        bodies.append({"name": "lid", "movable": False, "box": {"center": [2.3, 1.2], "size": [1.4, 0.2]}})
    scene = scene_from_dict({
        "name": "wall",
        "workspace": [0, 0, 3, 3],
        "robot": {"model": "car", "radius": 0.0, "start": list(start), "max_speed": 1.0},
        "bodies": bodies,
        "regions": [
            {"name": "p1", "polygon": [[0.3, 0.3], [0.8, 0.3], [0.8, 0.8], [0.3, 0.8]]},
            {"name": "p2", "polygon": [[2.2, 0.3], [2.7, 0.3], [2.7, 0.8], [2.2, 0.8]]},
        ],
    })
    ast = normalize(formula, scene.proposition_names)
    return scene, ast, TriangularDecomposition(scene), build_automaton(ast, scene.proposition_names)


def plan(formula=SEQUENCE, seed=1, time_limit=20.0, **kw):
    scene, ast, decomposition, automaton = wall_problem(formula, **kw)
    car = CarSystem(scene)
    return scene, ast, LTLPlanner(car, decomposition, automaton, seed=seed).solve(time_limit)


def region_letter(scene, x, y):
    inside = [r.name for r in scene.regions if r.shape.contains(Point(x, y))]
    return inside[0] if inside else ""


def replay(scene, controls, steps):
    """Replay the controls on a fresh car: the trace of every step (repeats collapsed) and the
    state after each control. Every step must be valid."""
    car = CarSystem(scene)
    state = car.start()
    letters, states = [region_letter(scene, *state[:2])], [state]
    for control, n in zip(controls, steps):
        assert 1 <= n <= 10
        step = car.propagate(state, control, n)
        assert step.stopped is None and len(step.states) == n
        letters += [region_letter(scene, x, y) for x, y, _ in step.states]
        state = step.states[-1]
        states.append(state)
    return [letter for i, letter in enumerate(letters) if i == 0 or letters[i - 1] != letter], states


def test_the_car_visits_p1_then_p2_around_the_wall():
    scene, ast, result = plan()
    assert result.solved and result.reason is None
    assert result.trace[0] == "" and result.trace[-1] == "p2" and "p1" in result.trace
    assert satisfies(result.trace, ast)
    assert len(result.controls) == len(result.steps) == len(result.durations) == len(result.states) - 1
    assert result.durations == pytest.approx([s * 0.025 for s in result.steps])
    assert result.stats.iterations > 0 and result.stats.tree_size > len(result.controls)

    # replaying the controls reproduces the states, and the trace of every step
    trace, states = replay(scene, result.controls, result.steps)
    assert trace == result.trace and states == result.states
    assert max(y for _, y, _ in result.states) > 2.2  # over the top of the wall


def test_a_run_is_a_function_of_its_seed():
    _, _, first = plan(seed=5)
    _, _, again = plan(seed=5)
    _, _, other = plan(seed=6)
    assert first.controls == again.controls and first.steps == again.steps
    assert first.controls != other.controls


def test_a_start_that_already_accepts_needs_no_motion():
    _, _, result = plan("F p1", start=(0.5, 0.5, 0.0))
    assert result.solved and result.controls == [] and result.trace == ["p1"]


def test_unsolvable_problems_say_why():
    _, _, result = plan(enclose_p2=True)
    assert not result.solved and result.reason == "unreachable"
    _, _, result = plan("F p2 & G !p1", start=(0.5, 0.5, 0.0))
    assert not result.solved and result.reason == "start-rejected"
    _, _, result = plan(time_limit=0.0)
    assert not result.solved and result.reason == "timeout"


def test_cancel_and_progress(monkeypatch):
    scene, _, decomposition, automaton = wall_problem()
    reports = []
    planner = LTLPlanner(CarSystem(scene), decomposition, automaton, seed=1,
                         progress=reports.append, should_stop=lambda: len(reports) >= 3)
    monkeypatch.setattr(ltl_planner, "PROGRESS_PERIOD", 0.0)
    result = planner.solve(20.0)
    assert not result.solved and result.reason == "stopped"
    assert len(reports) == 3
    for report in reports:
        assert set(report) == {"elapsed", "tree_size", "lead", "distance"}
        assert report["lead"][0] == "" and report["lead"][-1] == "p2" and "p1" in report["lead"]
        assert report["distance"] in (0, 1, 2)
    assert reports[-1]["tree_size"] >= reports[0]["tree_size"]


@pytest.mark.parametrize("name", ["rrt", "kpiece1", pytest.param("est", marks=pytest.mark.slow)])
def test_ompl_planners_solve_a_tiny_car_problem(name):
    from planner_backend.search.ompl_planners import solve_with_ompl

    scene, ast, decomposition, automaton = wall_problem("F p1 & G !p2", start=(0.6, 2.0, -1.5))
    result = solve_with_ompl(name, CarSystem(scene), decomposition, automaton, seed=2, time_limit=20.0)
    assert result.solved and result.trace[-1] == "p1"
    assert satisfies(result.trace, ast)
    assert len(result.controls) == len(result.steps) == len(result.states) - 1
    trace, states = replay(scene, result.controls, result.steps)
    assert trace == result.trace and states == result.states
    assert result.stats.iterations > 0 and result.stats.tree_size > 0


def test_unknown_ompl_planner_is_refused():
    from planner_backend.search.ompl_planners import solve_with_ompl

    scene, _, decomposition, automaton = wall_problem()
    with pytest.raises(ValueError, match="unknown OMPL planner 'sst'"):
        solve_with_ompl("sst", CarSystem(scene), decomposition, automaton)
