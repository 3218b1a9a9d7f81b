"""`run_plan`: Algorithm 3 from a scene to a certified, pictured plan (ARCHITECTURE.md).

The one entry point shared by `ontoplan plan`, the HTTP plan jobs and the benchmarks:
OntologyFormulation and Evaluate through the knowledge base, the automaton of ψ over every
region letter, the triangular decomposition, the system of the robot model, the planner, then
certification by replay against φ and, with `out_dir`, `trajectory.json`, `plan.png`, `plan.gif`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from kb.errors import BadInput
from kb.scene import Scene
from planner_backend.system import KnowledgeBase, knowledge_base

PLANNERS = ("ltl", "rrt", "kpiece1", "est")
#: How often the LTL planner aims a control at the lead's next triangle, per robot model, chosen
#: by measurement (BENCHMARKS.md, section 1): the car's lead is a reliable straight-line guide;
#: boxes in the pushing robot's way need exploration around them as much as a push ahead.
DIRECTED_PROBABILITY = {"car": 0.9, "sphere": 0.5}


def _check_arguments(scene: Scene, formula, planner: str, time_limit: float):
    if planner not in PLANNERS:
        raise BadInput(f"unknown planner {planner!r} (known: {', '.join(PLANNERS)})", "planner")
    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        raise BadInput(f"must be a positive number of seconds, got {time_limit!r}", "time_limit")
    formula = formula if formula is not None else scene.formula
    if formula is None:
        raise BadInput("no formula: the scene has none and none was given", "formula")
    return formula


def _make_system(scene: Scene, kb: KnowledgeBase, scene_id: str, knowledge: bool):
    if scene.robot.model == "car":
        from planner_backend.robots.car import CarSystem

        return CarSystem(scene)
    from planner_backend.robots.push_system import PushSystem

    return PushSystem(scene, kb, scene_id, knowledge=knowledge)


def _solve(planner: str, system, decomposition, automaton, *, seed, time_limit, progress, should_stop,
           guidance=None):
    if planner == "ltl":
        from planner_backend.search.ltl_planner import LTLPlanner

        knowledge = {} if guidance is None else {
            "triangle_cost": guidance.triangle_cost(decomposition),
            "guide": guidance.manoeuvres(system, decomposition)}
        return LTLPlanner(system, decomposition, automaton, seed=seed, progress=progress,
                          should_stop=should_stop,
                          directed_probability=DIRECTED_PROBABILITY[system.scene.robot.model],
                          **knowledge).solve(time_limit)
    from planner_backend.search.ompl_planners import solve_with_ompl

    return solve_with_ompl(planner, system, decomposition, automaton, seed=seed, time_limit=time_limit,
                           progress=progress, should_stop=should_stop)


def _robot_and_bodies(scene: Scene, states) -> tuple[np.ndarray, np.ndarray]:
    """Robot poses (n, 3) and movable-body poses (n, k, 3) of replayed states, for either model."""
    if scene.robot.model == "car":
        return np.asarray(states, dtype=float).reshape(-1, 3), np.zeros((len(states), 0, 3))
    from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS

    array = np.asarray(states, dtype=float)
    robot = np.column_stack([array[:, 0], array[:, 1], np.zeros(len(array))])
    bodies = array[:, ROBOT_FIELDS:].reshape(len(array), -1, BODY_FIELDS)[:, :, :3]
    return robot, bodies


def _pushing_steps(bodies: np.ndarray) -> np.ndarray:
    """(n,) whether a movable body moved in the step that reached each state."""
    from planner_backend.robots.push_system import MOVE_TOLERANCE

    moved = np.zeros(len(bodies), dtype=bool)
    if bodies.shape[1]:
        moved[1:] = np.abs(np.diff(bodies, axis=0)).max(axis=(1, 2)) > MOVE_TOLERANCE
    return moved


def _write_trajectory(path: Path, scene: Scene, result, robot, bodies, dt: float, formula, simplified):
    doc = {
        "scene": scene.name, "formula": formula, "simplified": simplified, "dt": dt,
        "controls": [list(map(float, c)) for c in result.controls],
        "steps": [int(s) for s in result.steps],
        "durations": [float(d) for d in result.durations],
        "robot": robot.round(6).tolist(),
        "bodies": {b.name: bodies[:, k].round(6).tolist() for k, b in enumerate(scene.movable_bodies)},
        "pushing": _pushing_steps(bodies).tolist(),
    }
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


@dataclass
class Solution:
    """What `solve_plan` found: the `plan` JSON (run_plan's, without the files), the planner's
    result (None when it never ran: an infeasible formula) and the certifying replay's states,
    E_init first, one per step; `dt` the seconds per step."""

    plan: dict
    result: object | None = None
    states: list = field(default_factory=list)
    dt: float = 0.0


def run_plan(scene: Scene, *, formula: str | None = None, seed: int = 0, time_limit: float = 60.0,
             knowledge: bool = True, planner: str = "ltl", kb: KnowledgeBase | None = None,
             out_dir: str | Path | None = None, pictures: bool = True,
             progress: Callable[[dict], None] | None = None,
             should_stop: Callable[[], bool] | None = None) -> dict:
    """Plan `formula` (default: the scene's) in `scene`; the contract's `plan` JSON plus
    `exit_code` (0 solved, 1 not solved in time, 2 infeasible), `tree_size`, `iterations`, `seed`,
    `planner`, `knowledge`, `reason` (why unsolved). Nothing is written when `out_dir` is None;
    the picture and the animation only with `pictures` (drawing them takes longer than most
    plans: `picture` and `animation` stay None without)."""
    solution = solve_plan(scene, formula=formula, seed=seed, time_limit=time_limit, knowledge=knowledge,
                          planner=planner, kb=kb, progress=progress, should_stop=should_stop)
    out, result = solution.plan, solution.result
    if out_dir is not None and out["solved"]:
        robot, bodies = _robot_and_bodies(scene, solution.states)
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        trajectory = _write_trajectory(out_dir / "trajectory.json", scene, result, robot, bodies,
                                       solution.dt, out["formula"], out["simplified"])
        out.update(trajectory=str(trajectory))
        if pictures:
            from planner_backend.render import draw, plan_title  # matplotlib: only to draw

            title = plan_title(out["formula"], out["simplified"], result.planning_time, result.solved)
            picture, animation = draw(scene, robot[:, :2], bodies, _pushing_steps(bodies), title, out_dir,
                                      solution.dt)
            out.update(picture=str(picture), animation=str(animation))
    return out


def solve_plan(scene: Scene, *, formula: str | None = None, seed: int = 0, time_limit: float = 60.0,
               knowledge: bool = True, planner: str = "ltl", kb: KnowledgeBase | None = None,
               progress: Callable[[dict], None] | None = None,
               should_stop: Callable[[], bool] | None = None, trace_prefix: Sequence[str] = ()) -> Solution:
    """`run_plan` without the files, keeping the planner's result and the replay's states.

    `trace_prefix` plans the rest of a task already under way (planner_backend/execution/executor.py):
    the letters the trace has read so far, the region of the scene's start last; the planner
    starts from the automaton state they lead to, and certification judges φ on the prefix
    followed by the replay's trace (`trace` is the replay's own)."""
    formula = _check_arguments(scene, formula, planner, time_limit)
    kb = knowledge_base(kb)
    scene_id = kb.load(scene)
    evaluation = kb.evaluate(scene_id, formula)
    phi, psi = evaluation["formula"], evaluation["simplified"]
    out = {"solved": False, "planning_time": 0.0, "formula": phi, "simplified": psi, "trace": [],
           "certified": False, "pushes": 0, "path_length": 0.0, "kb_queries": 0, "trajectory": None,
           "picture": None, "animation": None, "exit_code": 2, "tree_size": 0, "iterations": 0,
           "seed": seed, "planner": planner, "knowledge": knowledge, "reason": "infeasible"}
    if not evaluation["feasible"] or psi is None:
        return Solution(out)

    from planner_backend.search.automaton import build_automaton
    from planner_backend.certify import certify
    from planner_backend.search.decomposition import TriangularDecomposition

    automaton = build_automaton(kb.normal_form(psi), scene.proposition_names)
    if trace_prefix:
        initial = automaton.run(trace_prefix)
        if initial is None:
            return Solution({**out, "exit_code": 1, "reason": "start-rejected"})
        automaton = dataclasses.replace(automaton, initial=initial)
    guidance = None
    if knowledge and planner == "ltl" and scene.robot.model == "sphere":
        from planner_backend.guidance.knowledge import knowledge_guidance

        guidance = knowledge_guidance(scene, evaluation["bodies"], kb.constants())
        decomposition = TriangularDecomposition(scene, obstacles=guidance.obstacles)
    else:
        decomposition = TriangularDecomposition(scene)
    system = _make_system(scene, kb, scene_id, knowledge)
    try:
        result = _solve(planner, system, decomposition, automaton, seed=seed, time_limit=time_limit,
                        progress=progress, should_stop=should_stop, guidance=guidance)
    finally:
        if hasattr(system, "close"):
            system.close()
    # the system's own count also holds the INFERENCE queries of control sampling
    kb_queries = getattr(system, "kb_queries", result.stats.kb_queries)
    out.update(solved=result.solved, planning_time=round(result.planning_time, 4),
               kb_queries=kb_queries, tree_size=result.stats.tree_size,
               iterations=result.stats.iterations, exit_code=0 if result.solved else 1,
               reason=result.reason)
    if not result.solved:
        return Solution(out, result, dt=system.dt)

    certified, trace, states = certify(scene, result.controls, result.steps, phi, trace_prefix=trace_prefix,
                                       kb=kb)
    robot, bodies = _robot_and_bodies(scene, states)
    out.update(trace=trace, certified=certified, pushes=int(_pushing_steps(bodies).sum()),
               path_length=round(float(np.hypot(*np.diff(robot[:, :2], axis=0).T).sum()), 4))
    return Solution(out, result, states, system.dt)
