"""Re-planning during an execution: the robot brakes to rest, backs off the bodies it touches,
and the planner plans the rest of the task from the observed poses, from the automaton state
of the true trace so far (planner_backend/execution/executor.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from kb.scene import Scene
from planner_backend.execution.reference import Ended, Reference
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS

#: Re-plans one execution may make, and its steps, as a multiple of the first plan's (at least
#: `MIN_STEP_BUDGET`).
MAX_REPLANS = 6
STEP_BUDGET = 4
MIN_STEP_BUDGET = 600
#: Speed (m/s, rad/s) below which the robot and a body are at rest, and the most braking steps.
REST_SPEED = 1e-3
BRAKE_STEPS = 20
#: Clearance (m) the robot keeps from every body when it re-plans, and its speed (m/s) to get it.
BACK_OFF = 0.02
BACK_OFF_SPEED = 0.2


def replan(run, why: str) -> None:
    """Brake to rest, then plan the rest of the task from the observed poses; the execution
    `run` tracks the certified plan from there. Ended when no plan is to be had."""
    from planner_backend.plan import solve_plan

    executor = run.x
    if run.replans >= executor.max_replans:
        raise Ended("replans-exhausted", f"{why}, after {run.replans} re-plans")
    run.replans += 1
    run.events.append({"step": len(run.controls), "replan": why})
    brake(run)
    back_off(run)
    scene = scene_at(run.model, run.states[-1])
    solution = solve_plan(scene, formula=executor.formula, seed=executor.seed + run.replans,
                          time_limit=executor.time_limit, kb=executor.kb, trace_prefix=run.trace,
                          should_stop=run.should_stop, knowledge=executor.knowledge)
    plan = solution.plan
    if plan["exit_code"] == 2:
        nonvalid = executor.kb.evaluate(executor.kb.load(scene), executor.formula)["nonvalid"]
        closed = ", ".join(f"{n['proposition']} {n['reason']}" for n in nonvalid) or "none"
        raise Ended("infeasible", f"{why}; in the observed world the formula is infeasible "
                                  f"(nonvalid: {closed})")
    if not plan["solved"]:
        raise Ended("no-plan", f"{why}; re-planning found no plan ({plan['reason']})")
    result = solution.result
    run.reference = Reference.from_segments(result.controls, result.steps, solution.states)
    run.k = 0
    run.budget = max(run.budget, len(run.controls) + STEP_BUDGET * len(run.reference))


def brake(run) -> None:
    """Steps of `run` that bring the robot to rest, until every body is at rest too."""
    true = run.true
    for _ in range(BRAKE_STEPS):
        state = run.states[-1]
        speeds = np.abs(state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, 3:6])
        if math.hypot(state[2], state[3]) < REST_SPEED and (not len(speeds) or speeds.max() < REST_SPEED):
            return
        mass = true.robot_mass / true.dt
        run.step(true.world.clamp_force(-mass * state[2], -mass * state[3]))


def back_off(run) -> None:
    """Steps of `run` that move the robot BACK_OFF clear of the bodies it touches, then to rest:
    a plan starts from rest and, in the rule base, from a robot that overlaps nothing."""
    true, everyone = run.true, list(range(len(run.tracker.halves)))
    for _ in range(BRAKE_STEPS):
        state = run.states[-1]
        gaps, away = run.tracker.bodies_near(state, everyone)
        if not (gaps < BACK_OFF).any():
            break
        away = away[gaps < BACK_OFF].sum(axis=0)
        desired = away / np.hypot(*away) * BACK_OFF_SPEED
        mass = true.robot_mass / true.dt
        run.step(true.world.clamp_force(mass * (desired[0] - state[2]), mass * (desired[1] - state[3])))
    brake(run)


def scene_at(model: Scene, state) -> Scene:
    """`model` with the robot and the movable bodies where `state` has them."""
    poses = iter(state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :3].tolist())
    bodies = []
    for body in model.bodies:
        if body.movable:
            x, y, yaw = next(poses)
            body = dataclasses.replace(body, box=dataclasses.replace(body.box, center=(x, y), yaw=yaw))
        bodies.append(body)
    robot = dataclasses.replace(model.robot, start=(float(state[0]), float(state[1]), 0.0))
    return dataclasses.replace(model, robot=robot, bodies=tuple(bodies))
