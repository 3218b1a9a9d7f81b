"""Closed-loop execution of a plan in a true world (planner_backend/execution/model_error.py):
the executor and its loop; its pieces are in the modules beside it.

A plan is a sequence of open-loop forces that certifies in the world it was planned in. The
executor carries it out in a world whose masses, frictions, poses and actuator differ, observing
the true state after every control (one step of the plan's dt):

- tracking (tracking.py): the control is the plan's force plus a feedback on the robot's
  deviation from the reference (the plan's predicted states): a discrete PD law whose error
  dynamics have a double pole at `POLE`, for the mass the robot moves (its own, and along the
  normal of a contact the body it touches, as the scene knows it), then changed as little as it
  takes to keep `WALL_CLEARANCE` from fixed bodies and walls in the next step as the model
  predicts it;
- checking: when the true state has drifted from the reference by more than `TOLERANCE` (robot
  position, or a body's position plus its turn at its corners), the rest of the plan is rolled
  out from the observed state in the executor's model (the scene: masses and frictions as
  known), tracked with the same feedback (an open-loop roll-out is as fragile as the plan
  itself). If it still satisfies φ (the trace so far followed by the roll-out's, without
  touching a fixed body), the roll-out becomes the new reference (re-anchoring); if not, the
  rest of the plan is invalid or useless:
- re-planning (replanning.py): the robot brakes until it and every body are at rest (backing off a body it
  touches, so that the plan starts clear of everything), and the planner (`solve_plan`,
  knowledge mode, the executor's model) plans from the observed poses, starting from the
  automaton state of the true trace so far; its certified plan becomes the reference;
- the end: a plan ends where φ is just satisfied, often just inside the last region, so every
  reference (reference.py) ends with TAIL_STEPS steps that hold the robot where the plan ends (feeding forward
  the floor friction of a body it pushes there), and a robot a little behind still gets there;
- stalls (stalls.py): before re-planning or re-anchoring, a body the robot has been pushing for `STALL_STEPS`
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

import math
import time
from typing import Callable

import numpy as np

from kb.planar import RegionLetters
from kb.scene import Scene
from planner_backend.execution import replanning, stalls
from planner_backend.execution.reference import Ended, Execution, Reference, advance, motions
from planner_backend.execution.replanning import MAX_REPLANS, MIN_STEP_BUDGET, STEP_BUDGET
from planner_backend.execution.tracking import Tracker, fixed_rectangles
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS
from planner_backend.robots.push_system import PushSystem
from planner_backend.search.automaton import build_automaton

#: Deviation (m) from the reference beyond which the rest of the plan is checked.
TOLERANCE = 0.02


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
        self.fixed = fixed_rectangles(scene)
        #: the model's physics, for roll-outs (a run that learns has its own)
        self.nominal = PushSystem(scene, None, None, knowledge=False)

    def close(self):
        self.nominal.close()

    def run(self, world, reference: Reference, should_stop: Callable[[], bool] | None = None,
            system: PushSystem | None = None) -> Execution:
        """Execute `reference` (a plan of the nominal scene) in `world` (a model_error.TrueWorld),
        acting in `system` (default: a new `world.physics()`, closed at the end)."""
        begin = time.perf_counter()
        run = _Run(self, world, reference, should_stop, system)
        try:
            run.execute()
            reason, detail = "accepted", None
        except Ended as ended:
            reason, detail = ended.reason, ended.detail
        finally:
            run.close()
        return Execution(reason == "accepted", reason, detail, run.replans, run.reanchors, len(run.controls),
                         time.perf_counter() - begin, run.trace, run.events, run.states, run.controls)


class _Run:
    """One execution under way: the loop that steps the true world, checks the deviation and
    re-anchors on a roll-out; its tracking, its stalls and its re-plans are the modules beside
    this one, which read and step it."""

    def __init__(self, executor: Executor, world, reference: Reference, should_stop, system):
        self.x = executor
        self.should_stop = should_stop
        self.owned = [] if system is not None else [world.physics()]  # systems to close at the end
        self.true = system if system is not None else self.owned[0]
        self.model = executor.scene  # the executor's model: the scene, and what it learned
        self.nominal = executor.nominal
        self.tracker = Tracker(self.true, executor.scene.robot.radius, executor.fixed, executor.halves)
        self.tracker.know(self.model)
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

    def close(self):
        for system in self.owned:
            system.close()

    # --- the loop -------------------------------------------------------------------------

    def execute(self):
        accepting = self.x.automaton.accepting
        if self.z is None:
            raise Ended("rejected", "the start region already violates the formula")
        if self._deviation(self.states[-1], self.reference.states[0]) > self.x.tolerance:
            self._check()
        while self.z not in accepting:
            if self.should_stop is not None and self.should_stop():
                raise Ended("stopped", "execution was cancelled")
            reference, k = self.reference, self.k
            if k >= len(reference):
                replanning.replan(self, "the plan ended before the task was done")
                continue
            control = self.tracker.control(self.states[-1], self.touched[-1], reference, k)
            self.k += 1
            self.step(control, motions(reference.states[k], reference.states[k + 1]))
            if self.k < reference.planned and \
                    self._deviation(self.states[-1], reference.states[self.k]) > self.x.tolerance:
                self._check()

    def step(self, control, expected=None):
        """Apply `control` for one step in the true world; observe, read the letter, step φ.
        `expected`: how far the reference moved each body in this step (none: not tracking)."""
        if len(self.controls) >= self.budget:
            raise Ended("steps-exhausted", f"{self.budget} steps taken")
        state, touched = advance(self.true, self.states[-1], control)
        self.controls.append(control)
        if state is None:
            raise Ended(touched, "the robot touched a fixed body" if touched == "collision"
                        else "the robot left the workspace")
        self.states.append(state)
        self.touched.append(touched)
        self.expected.append(np.zeros(len(self.x.reach)) if expected is None else expected)
        letter = self.x.letter(*state[:2])
        if letter != self.trace[-1]:
            self.trace.append(letter)
            self.z = self.x.automaton.step(self.z, letter)
            if self.z is None:
                raise Ended("rejected", f"entering {letter or 'no region'} violates the formula")

    # --- deviation, stalls, roll-out, re-anchoring ----------------------------------------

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
        becomes the new reference when it still satisfies φ, else re-plan. A body found too heavy
        first (the module docstring's stalls) is learned, and the task re-planned."""
        for k in stalls.stalled(self.touched, self.expected, self.states):
            if stalls.probe(self, k):
                self._learn_too_heavy(k)
                replanning.replan(self, f"{self.model.movable_bodies[k].name} did not move under the "
                                        "robot's full force")
                return
        rolled = self._roll_out()
        if isinstance(rolled, str):
            replanning.replan(self, f"tracking the rest of the plan from the observed state {rolled}")
        else:
            self.reference, self.k = rolled, 0
            self.reanchors += 1

    def _learn_too_heavy(self, k: int):
        """The model now holds body k too heavy to push (stalls.too_heavy); its physics and the
        tracking's masses and frictions follow."""
        self.model = stalls.too_heavy(self.model, k)
        self.nominal = PushSystem(self.model, None, None, knowledge=False)
        self.owned.append(self.nominal)
        self.tracker.know(self.model)

    def _roll_out(self) -> Reference | str:
        """The rest of the reference's planned steps tracked from the observed state in the
        model, then its tail, as a new reference (the controls the tracking gave, the states
        predicted, and the same tail: where the plan ends, not where the prediction does); or
        what goes wrong before φ is satisfied: a fixed body touched, the workspace left, φ
        violated, or φ still unsatisfied at the end."""
        automaton = self.x.automaton
        state, touched = self.states[-1], self.touched[-1]
        z, letter = self.z, self.trace[-1]
        states, controls = [state], []

        def ahead(reference, k):
            nonlocal state, touched, z, letter
            control = self.tracker.control(state, touched, reference, k)
            state, touched = advance(self.nominal, state, control)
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
            control = ahead(self.reference, k)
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
            if isinstance(ahead(rolled, k), str):
                break
        return rolled if z in automaton.accepting else "ends with the formula unsatisfied"
