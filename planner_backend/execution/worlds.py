"""Plans executed in many true worlds: a plan read from its trajectory.json, replayed open-loop
(`plan --robustness`) and executed closed-loop (`ontoplan execute`, the plan jobs) in worlds
sampled from an error model (planner_backend/execution/model_error.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from kb.errors import BadInput, LimitExceeded
from kb.limits import MAX_PLAN_STEPS
from kb.scene import Scene
from planner_backend.execution.executor import Executor
from planner_backend.execution.reference import Reference
from planner_backend.robots.push_system import PushSystem
from planner_backend.system import knowledge_base


@dataclass(frozen=True)
class Plan:
    """A plan to execute: φ, `controls[i]` held for `steps[i]` steps, and the states of its
    replay in the scene (E_init first, one per step)."""

    formula: str
    controls: list
    steps: list[int]
    states: list

    def reference(self) -> Reference:
        return Reference.from_segments(self.controls, self.steps, self.states)


def plan_from_trajectory(scene: Scene, doc, where: str = "plan", kb=None) -> Plan:
    """The plan of a `trajectory.json` document (what `ontoplan plan` writes) for `scene`,
    replayed in it; BadInput naming the field at fault, or when it does not replay to its end.
    `kb` reads its formula (default: the in-process knowledge base)."""
    from planner_backend.certify import certify

    if not isinstance(doc, dict):
        raise BadInput("expected a trajectory.json object", where)
    if doc.get("scene") != scene.name:
        raise BadInput(f"the plan is for scene {doc.get('scene')!r}, not {scene.name!r}", f"{where}.scene")
    formula, controls, steps = doc.get("formula"), doc.get("controls"), doc.get("steps")
    if not isinstance(formula, str):
        raise BadInput("expected the plan's formula as a string", f"{where}.formula")
    if not isinstance(controls, list) or not controls:
        raise BadInput("expected a non-empty list of controls", f"{where}.controls")
    for i, control in enumerate(controls):
        if (not isinstance(control, list) or len(control) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                           for v in control)):
            raise BadInput(f"expected [fx, fy], got {control!r}", f"{where}.controls[{i}]")
    if not isinstance(steps, list) or len(steps) != len(controls):
        raise BadInput("expected one step count per control", f"{where}.steps")
    for i, n in enumerate(steps):
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise BadInput(f"expected a positive number of steps, got {n!r}", f"{where}.steps[{i}]")
    if sum(steps) > MAX_PLAN_STEPS:  # replayed below, a step at a time
        raise LimitExceeded(f"a plan of {sum(steps)} steps, more than the {MAX_PLAN_STEPS} allowed",
                            f"{where}.steps", limit=MAX_PLAN_STEPS)
    kb = knowledge_base(kb)
    try:
        kb.normal_form(formula, scene.proposition_names)
    except BadInput as exc:
        raise BadInput(str(exc), f"{where}.formula") from None
    _, _, states = certify(scene, controls, steps, formula, kb=kb)
    if len(states) != sum(steps) + 1:
        raise BadInput(f"the plan does not replay in this scene: it stops after {len(states) - 1} of its "
                       f"{sum(steps)} steps (a fixed body touched, or the workspace left)", where)
    return Plan(formula, controls, steps, states)


def open_loop_succeeds(world, plan: Plan, system: PushSystem, kb=None) -> bool:
    """Whether `plan`, replayed blindly in `world` (acting in `system`), satisfies φ."""
    from planner_backend.certify import certify

    return certify(world.scene, plan.controls, plan.steps, plan.formula, system=system, kb=kb)[0]


def robustness(scene: Scene, plan: Plan, model, worlds: int, seed: int = 0, kb=None) -> dict:
    """The share of `worlds` true worlds (model_error.sample_worlds) in which `plan`, replayed
    open-loop, is still accepted: `plan --robustness`."""
    from planner_backend.execution.model_error import sample_world

    accepted = 0
    for k in range(worlds):
        world = sample_world(scene, model, seed, k)
        system = world.physics()
        try:
            accepted += open_loop_succeeds(world, plan, system, kb)
        finally:
            system.close()
    return {"worlds": worlds, "accepted": accepted, "fraction": round(accepted / worlds, 4) if worlds else None,
            "model_error": model.to_dict(), "seed": seed}


def execute_in_worlds(scene: Scene, plan: Plan, model, *, worlds: int, seed: int = 0, kb=None,
                      time_limit: float = 60.0, planning_time: float = 0.0,
                      progress: Callable[[dict], None] | None = None,
                      should_stop: Callable[[], bool] | None = None, knowledge: bool = True) -> dict:
    """`plan` executed closed-loop and replayed open-loop in `worlds` true worlds of `scene`
    under `model`, seeded: the JSON of `ontoplan execute` (without its `plan`). `progress` is
    called after every world; `planning_time` (the plan's, 0 for a given plan) counts in
    `time_median`; re-plans are made with knowledge or, `knowledge` false, without."""
    from planner_backend.execution.model_error import sample_world

    kb = knowledge_base(kb)
    executor = Executor(scene, plan.formula, kb, seed=seed, time_limit=time_limit, knowledge=knowledge)
    reference = plan.reference()
    records = []
    try:
        for k in range(worlds):
            world = sample_world(scene, model, seed, k)
            system = world.physics()
            try:
                blind = open_loop_succeeds(world, plan, system, kb)
                execution = executor.run(world, reference, should_stop, system)
            finally:
                system.close()
            records.append({"world": k, **execution.to_dict(), "open_loop_succeeded": blind,
                            "deviation": world.deviation})
            if progress is not None:
                progress({"world": k + 1, "worlds": worlds, "succeeded": execution.succeeded,
                          "open_loop_succeeded": blind, "reason": execution.reason,
                          "replans": execution.replans, "time": round(execution.time, 4)})
            if execution.reason == "stopped":
                break
    finally:
        executor.close()
    replans = [r["replans"] for r in records]
    times = [planning_time + r["time"] for r in records]
    return {"formula": plan.formula, "knowledge": knowledge, "model_error": model.to_dict(), "seed": seed,
            "worlds": len(records),
            "succeeded": sum(r["succeeded"] for r in records),
            "open_loop_succeeded": sum(r["open_loop_succeeded"] for r in records),
            "replans": {"median": _median(replans), "max": max(replans, default=None)},
            "time_median": None if not times else round(_median(times), 4),
            "planning_time": planning_time, "records": records}


def _median(values):
    return None if not values else float(np.median(values))


def under_model_error(scene: Scene, trajectory, model, *, robustness_worlds: int | None = None,
                      worlds: int | None = None, seed: int = 0, kb=None, time_limit: float = 60.0,
                      planning_time: float = 0.0, progress: Callable[[dict], None] | None = None,
                      should_stop: Callable[[], bool] | None = None, knowledge: bool = True) -> dict:
    """What `plan --robustness` and the plan jobs add to a solved plan, from its `trajectory`
    (the path of the trajectory.json written): `robustness` (open-loop replays in
    `robustness_worlds` worlds) and `execution` (closed-loop in `worlds` worlds), each when
    asked for."""
    import json
    from pathlib import Path

    kb = knowledge_base(kb)
    plan = plan_from_trajectory(scene, json.loads(Path(trajectory).read_text(encoding="utf-8")), kb=kb)
    out = {}
    if robustness_worlds:
        out["robustness"] = robustness(scene, plan, model, robustness_worlds, seed, kb)
    if worlds:
        out["execution"] = execute_in_worlds(scene, plan, model, worlds=worlds, seed=seed, kb=kb,
                                             time_limit=time_limit, planning_time=planning_time,
                                             progress=progress, should_stop=should_stop, knowledge=knowledge)
    return out
