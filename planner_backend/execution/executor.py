"""Closed-loop execution of a plan in a true world (planner_backend/execution/model_error.py).

A plan is a sequence of open-loop forces that certifies in the world it was planned in. The
executor carries it out in a world whose masses, frictions, poses and actuator differ, observing
the true state after every control (one step of the plan's dt):

- tracking: the control is the plan's force plus a feedback on the robot's deviation from the
  reference (the plan's predicted states): a discrete PD law whose error dynamics have a double
  pole at `POLE`, for the mass the robot moves (its own, and along the normal of a contact the
  body it touches, as the scene knows it), then changed as little as it takes to keep
  `CLEARANCE` from fixed bodies and walls in the next step as the model predicts it;
- checking: when the true state has drifted from the reference by more than `TOLERANCE` (robot
  position, or a body's position plus its turn at its corners), the rest of the plan is rolled
  out from the observed state in the executor's model (the scene: masses and frictions as
  known), tracked with the same feedback (an open-loop roll-out is as fragile as the plan
  itself). If it still satisfies φ (the trace so far followed by the roll-out's, without
  touching a fixed body), the roll-out becomes the new reference (re-anchoring); if not, the
  rest of the plan is invalid or useless:
- re-planning: the robot brakes until it and every body are at rest (backing off a body it
  touches, so that the plan starts clear of everything), and the planner (`solve_plan`,
  knowledge mode, the executor's model) plans from the observed poses, starting from the
  automaton state of the true trace so far; its certified plan becomes the reference;
- the end: a plan ends where φ is just satisfied, often just inside the last region, so every
  reference ends with TAIL_STEPS steps that hold the robot where the plan ends (feeding forward
  the floor friction of a body it pushes there), and a robot a little behind still gets there;
- stalls: before re-planning or re-anchoring, a body the robot has been pushing for `STALL_STEPS`
  steps that has not moved while the reference moved it is probed with the robot's full force
  for `PROBE_STEPS` steps; if it still does not move, it is too heavy for this robot in this
  world. The executor's model then says so (its friction raised so that μ·m·g exceeds the force
  bound by `IMMOVABLE_MARGIN`), so the rule base classifies it immovable when re-planning: the
  planner goes another way, or Evaluate finds φ infeasible and execution ends with that reason.

Execution ends when the true trace satisfies φ (success), or with a reason: `collision` (the
robot touched a fixed body), `outside-workspace`, `rejected` (the trace violates φ),
`infeasible`, `no-plan` (a re-plan found nothing in its time limit), `replans-exhausted`
(`max_replans`), `steps-exhausted` (STEP_BUDGET times the plan's steps), `stopped`
(cancelled). Every count is bounded, so it always ends. With a zero error model the true world
is the nominal one, the feedback is zero and no check is ever due: the execution is the plan's
replay, float for float.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from kb.errors import BadInput, LimitExceeded
from kb.limits import MAX_PLAN_STEPS
from kb.planar import RegionLetters, distances_and_normals
from kb.scene import Scene
from planner_backend.search.automaton import build_automaton
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS, walls
from planner_backend.robots.push_system import PushSystem
from planner_backend.system import knowledge_base

#: Deviation (m) from the reference beyond which the rest of the plan is checked.
TOLERANCE = 0.02
#: Double pole of the robot's tracking-error dynamics per step (0: deadbeat, 1: no feedback).
POLE = 0.3
#: Steps at the end of a reference that hold the robot where the plan ends.
TAIL_STEPS = 10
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
#: Clearance (m) the tracking keeps from fixed bodies and walls (see `_Run._kept_clear`).
CLEARANCE = 0.015
#: A stall: steps in contact with a body that moved less than STALL_MOTION (m) while the
#: reference moved it more than STALL_EXPECTED (m); the probe's steps at full force.
STALL_STEPS = 5
STALL_MOTION = 1e-3
STALL_EXPECTED = 0.01
PROBE_STEPS = 5
#: How far beyond the force bound a body found too heavy is made in the executor's model.
IMMOVABLE_MARGIN = 1.5


@dataclass
class Reference:
    """What the executor tracks: one control per step and the predicted states, `states[0]`
    where the first control starts (so `len(states) == len(controls) + 1`)."""

    controls: list[tuple[float, float]]
    states: list[np.ndarray]
    planned: int = -1  # the steps before the tail (-1: all of them)

    def __post_init__(self):
        if self.planned < 0:
            self.planned = len(self.controls)

    @classmethod
    def from_segments(cls, controls: Sequence, steps: Sequence[int], states: Sequence) -> "Reference":
        """A plan's controls, `controls[i]` held for `steps[i]` steps, and its replayed states,
        with a tail."""
        per_step = [(float(c[0]), float(c[1])) for c, n in zip(controls, steps) for _ in range(int(n))]
        return cls(per_step, [np.asarray(s, dtype=float) for s in states[:len(per_step) + 1]]).with_tail()

    def with_tail(self, end=None) -> "Reference":
        """This reference followed by TAIL_STEPS steps that hold the robot at rest where it ends
        (or where the state `end` has it)."""
        rest = np.array(self.states[-1] if end is None else end, dtype=float)
        rest[2:4] = 0.0
        return Reference(self.controls + [(0.0, 0.0)] * TAIL_STEPS, self.states + [rest] * TAIL_STEPS,
                         len(self.controls))

    def __len__(self) -> int:
        return len(self.controls)


@dataclass
class Execution:
    """One execution: whether the true trace satisfied φ, why it ended (`reason`: "accepted" or
    a failure of the module docstring, with `detail`), the re-plans and re-anchorings made, the
    steps taken, its wall-clock time (re-planning included), the true trace, and the true states
    and the controls applied (E_init of the true world first)."""

    succeeded: bool
    reason: str
    detail: str | None
    replans: int
    reanchors: int
    steps: int
    time: float
    trace: list[str]
    events: list[dict] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list, repr=False)
    controls: list[tuple[float, float]] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict:
        return {"succeeded": self.succeeded, "reason": self.reason, "detail": self.detail,
                "replans": self.replans, "reanchors": self.reanchors, "steps": self.steps,
                "time": round(self.time, 4), "trace": self.trace, "events": self.events}


class _Ended(Exception):
    """Execution is over (raised from deep inside a step, caught by `Executor.run`)."""

    def __init__(self, reason: str, detail: str | None = None):
        super().__init__(reason)
        self.reason, self.detail = reason, detail


def _advance(system: PushSystem, state, control):
    """One step of `system`'s physics from `state`: (the new state, the movable bodies touched),
    or (None, "collision" | "outside-workspace")."""
    outcome = system.world.step(state, control, system.substeps)
    if outcome.fixed_contact:
        return None, "collision"
    new = outcome.snapshot
    x0, y0, x1, y1 = system.workspace
    if not (x0 <= new[0] <= x1 and y0 <= new[1] <= y1):
        return None, "outside-workspace"
    return new, outcome.touched


class Executor:
    """Executes plans of `scene` for `formula` (φ) in true worlds; re-plans through `kb` (see the
    module docstring), with knowledge or (`knowledge` false) as the paper's planner without it.
    `time_limit` bounds each re-plan, `seed` seeds them."""

    def __init__(self, scene: Scene, formula: str, kb, *, seed: int = 0, time_limit: float = 60.0,
                 max_replans: int = MAX_REPLANS, tolerance: float = TOLERANCE, knowledge: bool = True):
        self.scene = scene
        self.formula = formula
        self.kb = kb
        self.knowledge = knowledge
        self.seed = seed
        self.time_limit = time_limit
        self.max_replans = max_replans
        self.tolerance = tolerance
        self.automaton = build_automaton(kb.normal_form(formula), scene.proposition_names)
        self.letter = RegionLetters(scene.regions)
        self.halves = np.array([b.box.half for b in scene.movable_bodies]).reshape(-1, 2)
        self.reach = np.hypot(self.halves[:, 0], self.halves[:, 1])
        self.fixed = _fixed_rectangles(scene)
        #: the model's physics, for roll-outs (a run that learns has its own)
        self.nominal = PushSystem(scene, None, None, knowledge=False)

    def close(self):
        self.nominal.close()

    # --- one world ------------------------------------------------------------------------

    def run(self, world, reference: Reference, should_stop: Callable[[], bool] | None = None,
            system: PushSystem | None = None) -> Execution:
        """Execute `reference` (a plan of the nominal scene) in `world` (a model_error.TrueWorld),
        acting in `system` (default: a new `world.physics()`, closed at the end)."""
        begin = time.perf_counter()
        run = _Run(self, world, reference, should_stop, system)
        try:
            run.execute()
            reason, detail = "accepted", None
        except _Ended as ended:
            reason, detail = ended.reason, ended.detail
        finally:
            run.close()
        return Execution(reason == "accepted", reason, detail, run.replans, run.reanchors, len(run.controls),
                         time.perf_counter() - begin, run.trace, run.events, run.states, run.controls)


def _bounded(fx: float, fy: float, nx: float, ny: float, bound: float) -> tuple[float, float]:
    """(fx, fy) within `bound`, its component along the unit (nx, ny) kept first, the rest cut."""
    if math.hypot(fx, fy) <= bound:
        return fx, fy
    along = max(-bound, min(bound, fx * nx + fy * ny))
    tx, ty = fx - along * nx, fy - along * ny
    room = math.sqrt(max(0.0, bound ** 2 - along ** 2))
    scale = min(1.0, room / math.hypot(tx, ty)) if tx or ty else 0.0
    return along * nx + tx * scale, along * ny + ty * scale


def _fixed_rectangles(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres, yaws, half sizes) of the fixed bodies and of the workspace's walls (as the
    physics builds them): what the robot must never touch."""
    boxes = [(b.box.center, b.box.yaw, b.box.half) for b in scene.bodies if not b.movable]
    boxes += [(centre, 0.0, half) for centre, half in walls(scene.workspace)]
    return (np.array([c for c, _, _ in boxes]), np.array([y for _, y, _ in boxes]),
            np.array([h for _, _, h in boxes]))


class _Run:
    """The state of one execution."""

    def __init__(self, executor: Executor, world, reference: Reference, should_stop, system):
        self.x = executor
        self.should_stop = should_stop
        self.owned = [] if system is not None else [world.physics()]  # systems to close at the end
        self.true = system if system is not None else self.owned[0]
        self.model = executor.scene  # the executor's model: the scene, and what it learned
        self.nominal = executor.nominal
        self.reference = reference
        self.k = 0  # index of the next control in the reference
        self.budget = max(MIN_STEP_BUDGET, STEP_BUDGET * len(reference))
        self.replans = self.reanchors = 0
        self.events: list[dict] = []  # the re-plans: at which step, why
        state = self.true.start()
        self.states = [state]
        self.controls: list[tuple[float, float]] = []
        self.touched: list[frozenset[int]] = [frozenset()]  # per state: bodies touched reaching it
        self.expected: list[np.ndarray] = []  # per step: how far the reference moved each body
        letter = executor.letter(*state[:2])
        self.trace = [letter]
        self.z = executor.automaton.step(executor.automaton.initial, letter)
        self._know_bodies()

    def _know_bodies(self):
        """Masses and floor friction forces μ·m·g of the movable bodies in the model, by index."""
        bodies = self.model.movable_bodies
        self.body_mass = [b.mass for b in bodies]
        self.friction_force = [self.model.friction_force(b) for b in bodies]

    def close(self):
        for system in self.owned:
            system.close()

    # --- the loop -------------------------------------------------------------------------

    def execute(self):
        accepting = self.x.automaton.accepting
        if self.z is None:
            raise _Ended("rejected", "the start region already violates the formula")
        if self._deviation(self.states[-1], self.reference.states[0]) > self.x.tolerance:
            self._check()
        while self.z not in accepting:
            if self.should_stop is not None and self.should_stop():
                raise _Ended("stopped", "execution was cancelled")
            reference, k = self.reference, self.k
            if k >= len(reference):
                self._replan("the plan ended before the task was done")
                continue
            control = self._tracked(self.states[-1], self.touched[-1], reference, k)
            self.k += 1
            self._step(control, self._motions(reference.states[k], reference.states[k + 1]))
            if self.k < reference.planned and \
                    self._deviation(self.states[-1], reference.states[self.k]) > self.x.tolerance:
                self._check()

    def _step(self, control, expected=None):
        """Apply `control` for one step in the true world; observe, read the letter, step φ.
        `expected`: how far the reference moved each body in this step (none: not tracking)."""
        if len(self.controls) >= self.budget:
            raise _Ended("steps-exhausted", f"{self.budget} steps taken")
        state, touched = _advance(self.true, self.states[-1], control)
        self.controls.append(control)
        if state is None:
            raise _Ended(touched, "the robot touched a fixed body" if touched == "collision"
                         else "the robot left the workspace")
        self.states.append(state)
        self.touched.append(touched)
        self.expected.append(np.zeros(len(self.x.reach)) if expected is None else expected)
        letter = self.x.letter(*state[:2])
        if letter != self.trace[-1]:
            self.trace.append(letter)
            self.z = self.x.automaton.step(self.z, letter)
            if self.z is None:
                raise _Ended("rejected", f"entering {letter or 'no region'} violates the formula")

    def _tracked(self, state, touched, reference: Reference, k: int) -> tuple[float, float]:
        """`reference`'s control k plus the feedback on the deviation of `state` from its state k;
        `touched`: the bodies the robot touched in the step that reached `state`. The mass the
        feedback moves is the robot's, and along the normal of each contact the touched body's
        too (the robot slides along a face, and pushes along its normal). In the tail, the floor
        friction of the bodies it pushes is fed forward along the way left to go."""
        fx, fy = reference.controls[k]
        target = reference.states[k]
        ex, ey = target[0] - state[0], target[1] - state[1]
        evx, evy = target[2] - state[2], target[3] - state[3]
        if ex == ey == evx == evy == 0.0:
            return fx, fy
        dt = self.true.dt
        alpha = (1 - POLE) ** 2
        beta = 1 + alpha / 3 - POLE ** 2
        ax = (alpha * ex + beta * evx * dt) / dt ** 2
        ay = (alpha * ey + beta * evy * dt) / dt ** 2
        mass = self.true.robot_mass
        fx, fy = fx + mass * ax, fy + mass * ay
        if touched:
            _, away = self._bodies_near(state, list(touched))
            for k, (nx, ny) in zip(touched, away):
                along = self.body_mass[k] * (nx * ax + ny * ay)
                fx, fy = fx + along * nx, fy + along * ny
        gap = math.hypot(ex, ey)
        if touched and k >= reference.planned and gap > STALL_MOTION:
            feed = sum(self.friction_force[k] for k in touched) / gap
            fx, fy = fx + feed * ex, fy + feed * ey
        return self._kept_clear(state, *self.true.world.clamp_force(fx, fy))

    def _kept_clear(self, state, fx: float, fy: float) -> tuple[float, float]:
        """The force changed as little as it takes for the robot, as the model predicts its next
        step free of contacts (x' = x + v·dt + (2/3)·(f/m)·dt², three physics sub-steps), to keep
        CLEARANCE from every fixed body and wall it is near, or not to come closer where it is
        closer already; within the force bound, the component away from the walls first. An
        actuator 10 % off moves the robot about 7 mm in a step at full force: plans that graze
        a wall by less than that collide in a world that is not the scene."""
        dt, mass = self.true.dt, self.true.robot_mass
        x, y, vx, vy = state[0:4]
        reach = self.model.robot.radius + CLEARANCE + math.hypot(vx, vy) * dt + self.true.max_force / mass * dt ** 2
        distance, away = distances_and_normals((x, y), *self.x.fixed)
        for i in np.nonzero(distance < reach)[0][np.argsort(distance[distance < reach])]:
            gap = distance[i] - self.model.robot.radius
            nx, ny = away[i]
            target = min(CLEARANCE, gap)
            predicted = gap + (nx * vx + ny * vy) * dt + (2 / 3) * (nx * fx + ny * fy) / mass * dt ** 2
            if predicted < target:
                push = (target - predicted) * mass / ((2 / 3) * dt ** 2)
                fx, fy = _bounded(fx + push * nx, fy + push * ny, nx, ny, self.true.max_force)
        return fx, fy

    # --- deviation, roll-out, re-anchoring ------------------------------------------------

    def _deviation(self, state, target) -> float:
        """The largest of the robot's distance from `target` and every body's (its position's
        distance plus its turn times its half diagonal)."""
        worst = math.hypot(state[0] - target[0], state[1] - target[1])
        a = state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
        b = target[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
        if len(a):
            body = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]) + np.abs(a[:, 2] - b[:, 2]) * self.x.reach
            worst = max(worst, float(body.max()))
        return worst

    def _check(self):
        """Track the rest of the reference from the observed state in the model: the prediction
        becomes the new reference when it still satisfies φ, else re-plan."""
        if self._stalled_body() is not None:
            return
        rolled = self._roll_out()
        if isinstance(rolled, str):
            self._replan(f"tracking the rest of the plan from the observed state {rolled}")
        else:
            self.reference, self.k = rolled, 0
            self.reanchors += 1

    def _roll_out(self) -> Reference | str:
        """The rest of the reference's planned steps tracked from the observed state in the
        model, then its tail, as a new reference (the controls the tracking gave, the states
        predicted, and the same tail: where the plan ends, not where the prediction does); or what goes wrong before φ is satisfied: a fixed
        body touched, the workspace left, φ violated, or φ still unsatisfied at the end."""
        automaton = self.x.automaton
        state, touched = self.states[-1], self.touched[-1]
        z, letter = self.z, self.trace[-1]
        states, controls = [state], []

        def advance(reference, k):
            nonlocal state, touched, z, letter
            control = self._tracked(state, touched, reference, k)
            state, touched = _advance(self.nominal, state, control)
            if state is None:
                return f"touches a fixed body {k - self.k + 1} steps ahead" if touched == "collision" \
                    else f"leaves the workspace {k - self.k + 1} steps ahead"
            new = self.x.letter(*state[:2])
            if new != letter and z not in automaton.accepting:
                z, letter = automaton.step(z, new), new
                if z is None:
                    return f"violates the formula {k - self.k + 1} steps ahead, entering {new or 'no region'}"
            return control

        for k in range(self.k, self.reference.planned):
            control = advance(self.reference, k)
            if isinstance(control, str):
                if z in automaton.accepting:
                    break  # done before: execution ends there
                return control
            states.append(state)
            controls.append(control)
        rolled = Reference(controls, states).with_tail(self.reference.states[-1])
        for k in range(len(controls), len(rolled)):
            if z in automaton.accepting:
                break
            if isinstance(advance(rolled, k), str):
                break
        return rolled if z in automaton.accepting else "ends with the formula unsatisfied"

    # --- stalls ---------------------------------------------------------------------------

    def _stalled_body(self) -> int | None:
        """A body found too heavy (see the module docstring): its index, after re-planning
        with the model that says so; None when no body stalled or the probe moved it."""
        if len(self.expected) < STALL_STEPS:
            return None
        common = frozenset.intersection(*self.touched[-STALL_STEPS:])
        expected = np.sum(self.expected[-STALL_STEPS:], axis=0)
        moved = self._motions(self.states[-STALL_STEPS - 1], self.states[-1])
        for k in common:
            if moved[k] >= STALL_MOTION or expected[k] < STALL_EXPECTED:
                continue
            if self._probe(k):
                self._learn_immovable(k)
                self._replan(f"{self.model.movable_bodies[k].name} did not move under the robot's full force")
                return k
        return None

    @staticmethod
    def _motions(before, after) -> np.ndarray:
        """How far each body moved between two states (m)."""
        a = before[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
        b = after[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
        return np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])

    def _probe(self, k: int) -> bool:
        """Push body k with the robot's full force toward its centre for PROBE_STEPS steps:
        whether it stayed where it was."""
        before = self.states[-1]
        i = ROBOT_FIELDS + BODY_FIELDS * k
        for _ in range(PROBE_STEPS):
            state = self.states[-1]
            dx, dy = state[i] - state[0], state[i + 1] - state[1]
            norm = math.hypot(dx, dy)
            force = self.true.max_force / norm
            self._step((dx * force, dy * force))
        return self._motions(before, self.states[-1])[k] < STALL_MOTION

    def _learn_immovable(self, k: int):
        """The model now holds body k too heavy to push: friction with μ·m·g = the force bound
        times IMMOVABLE_MARGIN."""
        body = self.model.movable_bodies[k]
        friction = IMMOVABLE_MARGIN * self.model.robot.max_force / (body.mass * self.model.gravity)
        learned = dataclasses.replace(body, friction=max(body.friction, friction))
        self.model = dataclasses.replace(self.model, bodies=tuple(learned if b.name == body.name else b
                                                                  for b in self.model.bodies))
        self.nominal = PushSystem(self.model, None, None, knowledge=False)
        self.owned.append(self.nominal)
        self._know_bodies()

    # --- re-planning ----------------------------------------------------------------------

    def _replan(self, why: str):
        """Brake to rest, then plan the rest of the task from the observed poses."""
        from planner_backend.plan import solve_plan

        if self.replans >= self.x.max_replans:
            raise _Ended("replans-exhausted", f"{why}, after {self.replans} re-plans")
        self.replans += 1
        self.events.append({"step": len(self.controls), "replan": why})
        self._brake()
        self._back_off()
        state = self.states[-1]
        scene = self.scene_at(state)
        solution = solve_plan(scene, formula=self.x.formula, seed=self.x.seed + self.replans,
                              time_limit=self.x.time_limit, kb=self.x.kb, trace_prefix=self.trace,
                              should_stop=self.should_stop, knowledge=self.x.knowledge)
        plan = solution.plan
        if plan["exit_code"] == 2:
            nonvalid = self.x.kb.evaluate(self.x.kb.load(scene), self.x.formula)["nonvalid"]
            closed = ", ".join(f"{n['proposition']} {n['reason']}" for n in nonvalid) or "none"
            raise _Ended("infeasible", f"{why}; in the observed world the formula is infeasible "
                                       f"(nonvalid: {closed})")
        if not plan["solved"]:
            raise _Ended("no-plan", f"{why}; re-planning found no plan ({plan['reason']})")
        result = solution.result
        self.reference = Reference.from_segments(result.controls, result.steps, solution.states)
        self.k = 0
        self.budget = max(self.budget, len(self.controls) + STEP_BUDGET * len(self.reference))

    def _brake(self):
        """Steps that bring the robot to rest, until every body is at rest too."""
        true = self.true
        for _ in range(BRAKE_STEPS):
            state = self.states[-1]
            speeds = np.abs(state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, 3:6])
            if math.hypot(state[2], state[3]) < REST_SPEED and (not len(speeds) or speeds.max() < REST_SPEED):
                return
            mass = true.robot_mass / true.dt
            self._step(true.world.clamp_force(-mass * state[2], -mass * state[3]))

    def _back_off(self):
        """Steps that move the robot BACK_OFF clear of the bodies it touches, then to rest: a
        plan starts from rest and, in the rule base, from a robot that overlaps nothing."""
        true, everyone = self.true, list(range(len(self.x.reach)))
        for _ in range(BRAKE_STEPS):
            state = self.states[-1]
            gaps, away = self._bodies_near(state, everyone)
            if not (gaps < BACK_OFF).any():
                break
            away = away[gaps < BACK_OFF].sum(axis=0)
            desired = away / np.hypot(*away) * BACK_OFF_SPEED
            mass = true.robot_mass / true.dt
            self._step(true.world.clamp_force(mass * (desired[0] - state[2]), mass * (desired[1] - state[3])))
        self._brake()

    def _bodies_near(self, state, indices) -> tuple[np.ndarray, np.ndarray]:
        """Clearance between the robot's disc and each of the movable bodies `indices` (negative:
        overlap), and the unit vectors from them toward the robot."""
        poses = state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[indices]
        distance, away = distances_and_normals(state[:2], poses[:, :2], poses[:, 2], self.x.halves[indices])
        return distance - self.model.robot.radius, away

    def scene_at(self, state) -> Scene:
        """The executor's model with the robot and the movable bodies where `state` has them."""
        poses = iter(state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :3].tolist())
        bodies = []
        for body in self.model.bodies:
            if body.movable:
                x, y, yaw = next(poses)
                body = dataclasses.replace(body, box=dataclasses.replace(body.box, center=(x, y), yaw=yaw))
            bodies.append(body)
        robot = dataclasses.replace(self.model.robot, start=(float(state[0]), float(state[1]), 0.0))
        return dataclasses.replace(self.model, robot=robot, bodies=tuple(bodies))


# --- plans in many worlds --------------------------------------------------------------------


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
