"""The sphere robot that pushes boxes, as the LTL planner's `System` (paper Sec. 3.2, 4.3).

PROPAGATOR is `PhysicsWorld` (pure in its snapshot); this module adds VALIDITYCHECKER and
INFERENCE around it. Per step of `dt` (several physics sub-steps):

- invalid when the robot touches a fixed body or the workspace wall in any sub-step, or its
  reference point leaves the workspace;
- in knowledge mode, invalid when it touches a movable body from outside that body's active
  mRegions: asked as `kb.validity_batch` with the robot's new pose and the body poses of κ_j,
  the knowledge the step started from (paper: VALIDITYCHECKER(E_new, κ_j)), for all the contact
  steps of one control at once;
- INFERENCE: when a body moved in the step, κ_{j+1} is the knowledge of the new body poses,
  rounded to `POSE_QUANTUM`; the validity checks of the next steps use those poses. κ itself
  (the rule base's `inference` answer) is asked once per rounded configuration and bodies
  asked about, when it is first read: by `sample_control`, which aims directed pushes along
  active mRegions. So a step in which nothing moved never queries, a revisited configuration
  costs nothing, and the many intermediate configurations of a push that nothing reads cost
  nothing either (bench/README.md, planning, has what that saves). κ is a function of the
  state alone, which keeps propagation pure and replayable.
- Locality: a configuration is the poses of the bodies that are not where the scene put them
  (most of hundreds never move), and the questions name the bodies they are about: a contact's
  validity depends on the touched body's pose alone (prolog_rules/contact.pl), so it is asked
  with that pose only and remembered by it; κ is asked for the bodies near the robot.

With `knowledge=False` this is the paper's simple physics-based planner: the knowledge base is
never asked and contact with a movable body is allowed from anywhere.
"""

from __future__ import annotations

import math

import numpy as np

from kb.planar import inside_convex
from kb.scene import Scene
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS, PhysicsWorld
from planner_backend.system import Control, KnowledgeBase, StepResult

#: Rounding of body poses (m, rad) for the κ cache, and of the robot pose for validity answers.
POSE_QUANTUM = (0.01, 0.01)
_QUANTA = np.array([POSE_QUANTUM[0], POSE_QUANTUM[0], POSE_QUANTUM[1]])
#: A body whose pose changed less than this in a step did not move (m or rad).
MOVE_TOLERANCE = 1e-6


def _rounded(value: float, quantum: float) -> float:
    return round(round(value / quantum) * quantum, 6)


class PushSystem:
    """`System` of a sphere-robot scene; counts knowledge-base queries and pushing steps.
    `force_scale` is the physics' (PhysicsWorld): 1 but in a true world of model_error.py."""

    def __init__(self, scene: Scene, kb: KnowledgeBase | None, scene_id: str | None, *,
                 knowledge: bool = True, dt: float = 0.1, min_steps: int = 1, max_steps: int = 10,
                 force_scale: float = 1.0):
        if knowledge and (kb is None or scene_id is None):
            raise ValueError("knowledge mode needs a knowledge base and a loaded scene id")
        self.scene = scene
        self.kb = kb
        self.scene_id = scene_id
        self.knowledge = knowledge
        self.world = PhysicsWorld(scene, force_scale=force_scale)
        self.substeps = max(1, round(dt / self.world.time_step))
        self.dt = self.substeps * self.world.time_step
        self.min_steps = min_steps
        self.max_steps = max_steps
        self.max_force = scene.robot.max_force
        self.max_speed = scene.robot.max_speed
        self.robot_mass = self.world.robot_mass
        self.workspace = scene.workspace
        self.body_names = self.world.movable_names
        self._index = {name: k for k, name in enumerate(self.body_names)}
        self._initial_poses = self.poses(self.world.initial).copy()
        self._scene_poses = [tuple(p) for p in self._initial_poses.tolist()]
        self._circumradius = np.array([math.hypot(*b.box.size) / 2 for b in scene.movable_bodies])
        self.control_bounds = ((-self.max_force, -self.max_force), (self.max_force, self.max_force))
        self.kb_queries = 0
        self.pushes = 0
        self._kappa: dict[tuple, dict] = {}
        self._validity: dict[tuple, bool] = {}
        #: how deep an mRegion is (the rule base's depth, in robot radii): a point in one lies
        #: that near its body
        self.mregion_depth = kb.constants()["mregion_depth_radii"] * scene.robot.radius if knowledge else None

    def close(self):
        self.world.close()

    # --- System protocol ------------------------------------------------------------------

    def start(self) -> np.ndarray:
        return self.world.initial

    def position(self, state) -> tuple[float, float]:
        return float(state[0]), float(state[1])

    def sample_control(self, rng: np.random.Generator, state, toward=None) -> Control:
        """A force in the disc of radius max_force; with `toward`, aimed there (±0.35 rad) with
        at least half the maximal force, so that the robot gets there and can push on the way.

        In knowledge mode κ also shapes directed controls (SampleControlAndSteps): when the robot
        stands in an active mRegion whose push leads toward the target, the force is that push,
        straight at the body's centre, so the box slides instead of being glanced off."""
        if toward is None:
            angle = rng.uniform(-math.pi, math.pi)
            magnitude = self.max_force * math.sqrt(rng.uniform(0.0, 1.0))
            return (magnitude * math.cos(angle), magnitude * math.sin(angle))
        heading = (toward[0] - state[0], toward[1] - state[1])
        push = self._push_toward(state, heading) if self.knowledge else None
        if push is not None:
            angle = math.atan2(push[1], push[0]) + rng.normal(0.0, 0.05)
            magnitude = self.max_force * rng.uniform(0.8, 1.0)
        else:
            angle = math.atan2(heading[1], heading[0]) + rng.normal(0.0, 0.35)
            magnitude = self.max_force * rng.uniform(0.5, 1.0)
        return (magnitude * math.cos(angle), magnitude * math.sin(angle))

    def _push_toward(self, state, heading) -> tuple[float, float] | None:
        """The push direction of a useful mRegion of κ (the robot can stand there, the push has
        travel) that holds the robot's point and points within 90° of `heading`, or None."""
        x, y = float(state[0]), float(state[1])
        near = self.bodies_near(state, (x, y), self.mregion_depth)
        if not near:
            return None
        bodies = self.kappa(self.body_key(state), near)["bodies"]
        poses = self.poses(state)
        for name in near:
            for mregion in bodies[name].get("mregions", ()):
                if mregion["useful"] and inside_convex(mregion["polygon"], x, y):
                    cx, cy = np.mean(mregion["polygon"], axis=0).tolist()
                    bx, by = poses[self._index[name], :2].tolist()
                    dx, dy = bx - cx, by - cy
                    if dx * heading[0] + dy * heading[1] > 0:
                        return dx, dy
        return None

    def propagate(self, state, control: Control, steps: int) -> StepResult:
        """PROPAGATOR for all steps first (physics alone ends at a fixed-body contact or at the
        workspace's edge), then VALIDITYCHECKER's knowledge part for every step with a contact in
        one batched query, and the result cut before the first invalid step. Propagation is pure,
        so this is exactly what checking step by step gives, in one knowledge query per control
        instead of one per step (one HTTP round trip with `--kb-url`)."""
        world = self.world
        x0, y0, x1, y1 = self.workspace
        queries_before, stopped = self.kb_queries, None
        states, moved, contacts = [], [], []  # per step: the state, whether a body moved, (κ_j key, touched)
        key = self.body_key(state) if self.knowledge else None
        previous = state
        for _ in range(steps):
            outcome = world.step(previous, control, self.substeps)
            if outcome.fixed_contact:
                stopped = "fixed-body"
                break
            new = outcome.snapshot
            if not (x0 <= new[0] <= x1 and y0 <= new[1] <= y1):
                stopped = "outside-workspace"
                break
            states.append(new)
            moved.append(self._bodies_moved(previous, new))
            if self.knowledge:
                contacts.append((key, outcome.touched))
                if moved[-1]:
                    key = self.body_key(new)
            previous = new
        if self.knowledge:
            first_invalid = self._first_invalid_contact(states, contacts)
            if first_invalid is not None:
                del states[first_invalid:], moved[first_invalid:]
                stopped = "not-in-active-mregion"
        pushes = sum(moved)
        self.pushes += pushes
        return StepResult(states, stopped, pushes, self.kb_queries - queries_before)

    # --- knowledge ------------------------------------------------------------------------

    def poses(self, state) -> np.ndarray:
        """(k, 3): x, y, yaw of every movable body in `state`, in the scene's order."""
        return state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :3]

    def body_poses(self, state) -> list[tuple[float, float, float]]:
        """(x, y, yaw) of every movable body in `state`, in the scene's order."""
        return [tuple(p) for p in self.poses(state).tolist()]

    def body_key(self, state) -> tuple:
        """The configuration of `state`, the key of its κ: (index, x, y, yaw), rounded, of every
        movable body not where the scene put it, in the scene's order."""
        poses = self.poses(state)
        moved = np.nonzero(np.abs(poses - self._initial_poses).max(axis=1) > MOVE_TOLERANCE)[0]
        rounded = np.round(np.round(poses[moved] / _QUANTA) * _QUANTA, 6)
        return tuple((int(k), *p) for k, p in zip(moved.tolist(), rounded.tolist()))

    def pose_in(self, key: tuple, index: int) -> tuple[float, float, float]:
        """The pose of movable body `index` in configuration `key`."""
        for k, x, y, yaw in key:
            if k == index:
                return (x, y, yaw)
        return self._scene_poses[index]

    def bodies_near(self, state, point, distance: float) -> list[str]:
        """The movable bodies of `state` whose footprint may come within `distance` of `point`
        (their circumscribed circles do), in the scene's order."""
        xy = self.poses(state)[:, :2]
        d2 = ((xy - np.asarray(point)) ** 2).sum(axis=1)
        return [self.body_names[k] for k in np.nonzero(d2 <= (self._circumradius + distance) ** 2)[0].tolist()]

    def kb_state(self, key: tuple, robot=(None, None), bodies=None) -> dict:
        """A knowledge-base state (ARCHITECTURE.md) of configuration `key` and a robot point: the
        bodies `key` moves (those of `bodies` among them, when given); the others stand where
        the scene put them."""
        rx, ry = robot
        if rx is None:
            rx, ry = self.scene.robot.start[:2]
        names = self.body_names
        return {"robot": [rx, ry, 0.0],
                "bodies": {names[k]: [x, y, yaw] for k, x, y, yaw in key
                           if bodies is None or names[k] in bodies}}

    def kappa(self, key: tuple, focus=None) -> dict:
        """INFERENCE for configuration `key`, of the bodies named in `focus` (all when None),
        asked once per key and focus."""
        memo = (key, None if focus is None else tuple(focus))
        kappa = self._kappa.get(memo)
        if kappa is None:
            kappa = self.kb.inference(self.scene_id, self.kb_state(key), focus=focus)
            self.kb_queries += 1
            self._kappa[memo] = kappa
        return kappa

    def _first_invalid_contact(self, states, contacts) -> int | None:
        """The index of the first step whose contacts κ_j does not allow, or None. A contact's
        answer depends on the touched bodies' poses in κ_j and the robot's point (rounded): it is
        memoised by them, and the unknown ones are asked in one `validity_batch` query."""
        qp = POSE_QUANTUM[0]
        memos = []
        for new, (key, touched) in zip(states, contacts):
            if not touched:
                memos.append(None)
                continue
            robot = (_rounded(new[0], qp), _rounded(new[1], qp))
            memos.append((robot, tuple((self.body_names[i], self.pose_in(key, i)) for i in sorted(touched))))
        unknown = list(dict.fromkeys(m for m in memos if m is not None and m not in self._validity))
        if unknown:
            checks = [({"robot": [rx, ry, 0.0], "bodies": {name: list(pose) for name, pose in touched}},
                       [name for name, _ in touched]) for (rx, ry), touched in unknown]
            answers = self.kb.validity_batch(self.scene_id, checks)
            self.kb_queries += 1
            for memo, answer in zip(unknown, answers):
                self._validity[memo] = bool(answer["valid"])
        return next((i for i, m in enumerate(memos) if m is not None and not self._validity[m]), None)

    @staticmethod
    def _bodies_moved(before, after) -> bool:
        if len(before) == ROBOT_FIELDS:
            return False
        poses_before = before[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :3]
        poses_after = after[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :3]
        return bool(np.abs(poses_after - poses_before).max() > MOVE_TOLERANCE)
