"""The pybullet world of a sphere-robot scene: PROPAGATOR as a pure function of a snapshot.

Design (why it looks like this):

- One pybullet client per `PhysicsWorld`, in DIRECT mode, and every call names it: several
  worlds live in one process (planner + certification) without seeing each other.
- Determinism: fixed time step, fixed solver iterations, deterministic overlapping pairs, and
  all dynamic bodies in one simulation island (`_movable_box`). The
  world's whole dynamic state is the snapshot; `restore` first parks every dynamic body out of
  reach and runs one collision pass, so no contact cached from an earlier, unrelated state
  survives into the next step. Every step (`step`) starts from such a restore, so a step depends
  on (snapshot, control, sub-steps) only: a long-lived world and a fresh one give the same
  floats, and the world between two steps is exactly its snapshot (the paper's
  E_{i+1} = PROPAGATOR(E_i, u, Δt)), whatever the calls are cut into.
- Locality: a step simulates only the boxes that something moving could touch within it
  (`local_boxes`: near the robot, moving, or touching such a box); the others are not in the
  pybullet world at all, and keep their poses. In a scene of hundreds of boxes most are metres
  from the robot, and a resting multibody costs pybullet as much as a moving one (PAMO*'s
  observation that objects far from the robot stay intact, applied to the simulator). The
  boxes of a step are a function of its snapshot, and they enter the world in one fixed order
  (`_hold`), so the world of a step, body for body, is the same whatever came before.
- Planar motion by construction: the robot and every movable box hang on joints of a fixed,
  shapeless base (robot: prismatic x, prismatic y; box: prismatic x, prismatic y, revolute z),
  at the height that puts them on the floor. They cannot fly, tip or sink, and gravity is
  carried by the joints. (Free bodies standing on a pybullet floor were tried first: sliding
  boxes sank centimetres into the floor and, with roll and pitch locked by inertia, spun.)
  Fixed bodies are static rigid bodies in maximal coordinates: cheaper to step.
- Floor friction: there is no floor body (nothing would rest on it), so the floor's Coulomb
  friction is applied on the joints, as velocity motors with target 0 whose
  force bound is the friction: μ·m·g opposite to the sliding direction (split over x and y by
  the current velocity; μ·m·g per axis at rest), and about z the torque μ·m·g·c, with c the
  mean distance of the footprint from its centre (uniform pressure). This is the planar
  pushing model with a decoupled limit surface. The scene's μ is the box–floor coefficient
  itself; pybullet's contact friction (the product of the two bodies' coefficients) is used
  only between bodies: fixed bodies and walls have 1.0, so box–wall friction is the box's μ,
  and the robot has 0, so it pushes along contact normals and slides along what it touches.
- Controls: a planar force (fx, fy), |f| ≤ max_force, applied on the robot's joints every
  sub-step; the robot's speed is clamped to max_speed after every sub-step.

Snapshot layout (one float64 array): robot x, y, vx, vy, then per movable body (scene order)
x, y, yaw, vx, vy, ωz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from kb.planar import mean_radius, wall_boxes
from kb.scene import Scene
from planner_backend.robots.locality import REST_SPEED, WAKE_MARGIN, LocalBoxes

ROBOT_FIELDS = 4
BODY_FIELDS = 6
WALL_THICKNESS = 0.5
WALL_HEIGHT = 1.0
FAR_AWAY = 1e4  # where `restore` parks dynamic bodies to drop cached contacts
CARRIER_MASS = 1e-6  # kg: the shapeless intermediate links of a planar joint chain
#: Scenes of more boxes than this simulate only the boxes a step may touch (in fewer, all of them
#: are always in the world: the boxes a step leaves alone cost less than taking them in and out).
LOCAL_ABOVE = 24
_FLAT = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class StepOutcome:
    """One PROPAGATOR step: the new snapshot, whether a fixed body was touched (then no
    snapshot), and the movable bodies touched in any sub-step (their indices in the scene's
    movable bodies)."""

    snapshot: np.ndarray | None
    fixed_contact: bool
    touched: frozenset[int]


@dataclass(frozen=True)
class Contacts:
    """What the robot touched in a sub-step: a fixed body or wall, and which movable bodies (their
    indices)."""

    fixed: bool
    movable: frozenset[int]


class PhysicsWorld:
    """A scene in its own pybullet client. `close()` frees it (also on garbage collection)."""

    def __init__(self, scene: Scene, *, time_step: float = 1.0 / 30.0, solver_iterations: int = 20,
                 force_scale: float = 1.0):
        """`force_scale` multiplies every control force after clamping: an actuator that is not
        what the scene says (a true world of planner_backend/execution/model_error.py), 1 for the scene's."""
        if scene.robot.model != "sphere":
            raise ValueError("PhysicsWorld simulates the sphere robot only")
        self.scene = scene
        self.time_step = time_step
        self.max_force = scene.robot.max_force
        self.max_speed = scene.robot.max_speed
        self.force_scale = force_scale
        self.movable_names = tuple(b.name for b in scene.movable_bodies)
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setPhysicsEngineParameter(fixedTimeStep=time_step, numSolverIterations=solver_iterations,
                                     numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=c)
        pb.setGravity(0, 0, -scene.gravity, physicsClientId=c)
        self.fixed_ids = {self._static_box((*b.box.center, b.box.height / 2), b.box.yaw,
                                           (*b.box.size, b.box.height)): b.name
                          for b in scene.bodies if not b.movable}
        self.wall_ids = tuple(self._walls(scene.workspace))
        self._obstacles = frozenset(self.fixed_ids) | frozenset(self.wall_ids)
        self._movable = scene.movable_bodies
        self._shapes: dict[int, int] = {}  # box index -> its collision shape, made once
        #: per box: sliding friction force μ·m·g and friction torque μ·m·g·c
        self._friction = tuple((scene.friction_force(b), scene.friction_force(b) * mean_radius(b.box.size))
                               for b in scene.movable_bodies)
        self._everyone = list(range(len(self._movable)))
        #: the boxes in the pybullet world, ascending, and their pybullet ids; what pybullet holds
        #: of each (None once pybullet has moved it) and whether its friction motors are on
        self._present: list[int] = []
        self._uid: dict[int, int] = {}
        self._index_of: dict[int, int] = {}
        self._placed: dict[int, list | None] = {}
        self._motors_on: dict[int, bool] = {}
        self.robot = self._robot(scene.robot)  # first: every box is tied to it (`_movable_box`)
        if len(self._movable) <= LOCAL_ABOVE:  # every box in the world for good
            self._hold(self._everyone)
        self.robot_mass = scene.robot.mass + 2 * CARRIER_MASS  # with its joints' carriers
        self.initial = self._initial_snapshot(scene)
        self._locality = LocalBoxes(np.array([b.box.size for b in scene.movable_bodies]),
                                    self.initial[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS).copy(), scene.robot.radius,
                                    self.max_speed, self.max_force, [f for f, _ in self._friction])
        self._reach_of = self._locality.reach.tolist()
        self._robot_reach = self._locality.robot_reach
        self.restore(self.initial)

    # --- construction ---------------------------------------------------------------------

    def _static_box(self, position, yaw, size) -> int:
        c = self.client
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[v / 2 for v in size], physicsClientId=c)
        body = pb.createMultiBody(0, shape, basePosition=position, useMaximalCoordinates=True,
                                  baseOrientation=pb.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=c)
        pb.changeDynamics(body, -1, lateralFriction=1.0, restitution=0.0, physicsClientId=c)
        return body

    def _walls(self, workspace):
        """The workspace boundary as four fixed boxes just outside it (`walls`)."""
        for (x, y), (hx, hy) in walls(workspace):
            yield self._static_box((x, y, WALL_HEIGHT / 2), 0.0, (2 * hx, 2 * hy, WALL_HEIGHT))

    def _planar_chain(self, height: float, shape: int, mass: float, yaw_joint: bool) -> int:
        """A fixed shapeless base at `height` carrying `shape` on prismatic x, prismatic y (and a
        revolute z): the joint positions are the body's planar pose in world coordinates."""
        c = self.client
        types = [pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC] + ([pb.JOINT_REVOLUTE] if yaw_joint else [])
        n = len(types)
        body = pb.createMultiBody(
            baseMass=0, basePosition=(0, 0, height),
            linkMasses=[CARRIER_MASS] * (n - 1) + [mass],
            linkCollisionShapeIndices=[-1] * (n - 1) + [shape], linkVisualShapeIndices=[-1] * n,
            linkPositions=[(0, 0, 0)] * n, linkOrientations=[_FLAT] * n,
            linkInertialFramePositions=[(0, 0, 0)] * n, linkInertialFrameOrientations=[_FLAT] * n,
            linkParentIndices=list(range(n)), linkJointTypes=types,
            linkJointAxis=[(1, 0, 0), (0, 1, 0), (0, 0, 1)][:n], physicsClientId=c)
        for link in range(-1, n):
            pb.changeDynamics(body, link, restitution=0.0, linearDamping=0.0, angularDamping=0.0,
                              jointDamping=0.0, physicsClientId=c)
        return body

    def _movable_box(self, k: int) -> int:
        c, body = self.client, self._movable[k]
        (sx, sy), h = body.box.size, body.box.height
        if k not in self._shapes:
            self._shapes[k] = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(sx / 2, sy / 2, h / 2),
                                                      physicsClientId=c)
        uid = self._planar_chain(h / 2, self._shapes[k], body.mass, yaw_joint=True)
        pb.changeDynamics(uid, 2, lateralFriction=body.friction, physicsClientId=c)
        # One island: a gear of zero force from the robot to the box, which never acts. Bullet
        # sorts its multibody constraints (the friction motors among them) by island with an
        # unstable sort, and islands are numbered from a union-find over contact pairs whose
        # order depends on the broadphase's history; so a world that lived through other steps
        # solved the same step in another order, and its floats differed in the last bits,
        # which contacts amplify. With every dynamic body in the robot's island, the order is
        # the order of creation (`_hold`), whatever came before.
        tie = pb.createConstraint(self.robot, 1, uid, 2, pb.JOINT_GEAR, (0, 0, 1), (0, 0, 0), (0, 0, 0),
                                  physicsClientId=c)
        pb.changeConstraint(tie, gearRatio=1, maxForce=0, physicsClientId=c)
        return uid

    def _robot(self, robot) -> int:
        c = self.client
        sphere = pb.createCollisionShape(pb.GEOM_SPHERE, radius=robot.radius, physicsClientId=c)
        uid = self._planar_chain(robot.radius, sphere, robot.mass, yaw_joint=False)
        pb.changeDynamics(uid, 1, lateralFriction=0.0, physicsClientId=c)
        # joints start with velocity motors; switch them off so the control force is the only drive
        pb.setJointMotorControlArray(uid, (0, 1), pb.VELOCITY_CONTROL, forces=(0, 0), physicsClientId=c)
        return uid

    def _initial_snapshot(self, scene) -> np.ndarray:
        state = [scene.robot.start[0], scene.robot.start[1], 0.0, 0.0]
        for b in scene.movable_bodies:
            state += [b.box.center[0], b.box.center[1], b.box.yaw, 0.0, 0.0, 0.0]
        return np.array(state, dtype=np.float64)

    def close(self):
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone already
            pass

    # --- the boxes a step simulates -------------------------------------------------------

    def local_boxes(self, snapshot: np.ndarray, horizon: float) -> list[int]:
        """The boxes a step of `horizon` seconds from `snapshot` simulates, ascending: those that
        anything moving could touch by then (planner_backend/robots/locality.py)."""
        return self._locality(snapshot[0:2], snapshot[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS), horizon)

    def _hold(self, wanted: list[int]) -> None:
        """Make the world's boxes `wanted` (ascending), always created in ascending order: boxes
        from the first that differs on are removed last first, then the rest added in order.
        Bullet keeps its bodies, colliders and constraints in arrays in the order they were
        added; removing from the end keeps the order of the rest. So the world of a step is
        the same, body for body and in the same order, whatever the steps before it: its
        floats depend on the step alone."""
        present = self._present
        same = 0
        while same < min(len(present), len(wanted)) and present[same] == wanted[same]:
            same += 1
        c = self.client
        for k in reversed(present[same:]):
            pb.removeBody(self._uid[k], physicsClientId=c)
            del self._index_of[self._uid.pop(k)]
        del present[same:]
        for k in wanted[same:]:
            uid = self._movable_box(k)
            self._uid[k], self._index_of[uid] = uid, k
            self._placed[k], self._motors_on[k] = None, True
            present.append(k)

    # --- snapshot and restore -------------------------------------------------------------

    def _set_joints(self, uid: int, positions, velocities):
        joints = list(range(len(positions)))
        pb.resetJointStatesMultiDof(uid, joints, targetValues=[[q] for q in positions],
                                    targetVelocities=[[v] for v in velocities], physicsClientId=self.client)

    def restore(self, snapshot: np.ndarray, horizon: float | None = None):
        """Put the world into `snapshot`, for a step of `horizon` seconds (default: one physics
        step), with no contact remembered from before and every friction motor set from the
        snapshot alone. In a scene of more than LOCAL_ABOVE boxes only those the step may touch
        (`local_boxes`) are in the world; the others are not simulated at all. Of the boxes in
        the world, one that nothing can reach within the step, that pybullet holds exactly as
        the snapshot has it and that touches nothing is left as it is: it is already so."""
        if horizon is None:
            horizon = self.time_step
        s = snapshot.tolist()
        self._snapshot = snapshot
        self._robot_state = s[0:4]
        local = self.local_boxes(snapshot, horizon) if len(self._movable) > LOCAL_ABOVE else self._everyone
        self._hold(local)
        self._local = local
        self._boxes = boxes = {k: s[ROBOT_FIELDS + BODY_FIELDS * k: ROBOT_FIELDS + BODY_FIELDS * (k + 1)]
                               for k in local}
        self._awake = dict.fromkeys(local, False)
        self._update_awake(local, settle=False)
        self._wakeable = self._wakeable_boxes(horizon)
        wakeable, c, uid = set(self._wakeable), self.client, self._uid
        placed = [k for k in local
                  if k in wakeable or self._placed[k] != boxes[k]
                  or pb.getContactPoints(bodyA=uid[k], physicsClientId=c)]
        self._set_joints(self.robot, (FAR_AWAY, FAR_AWAY), (0.0, 0.0))
        for k in placed:
            self._set_joints(uid[k], (FAR_AWAY * (k + 2), FAR_AWAY, 0.0), (0.0, 0.0, 0.0))
        pb.performCollisionDetection(physicsClientId=c)
        self._set_joints(self.robot, s[0:2], s[2:4])
        for k in placed:
            self._set_joints(uid[k], boxes[k][:3], boxes[k][3:])
            self._placed[k] = list(boxes[k])
        for k in local:
            if not self._awake[k] and self._motors_on[k]:
                self._motors(k, 0.0, 0.0, 0.0)

    def snapshot(self) -> np.ndarray:
        """The current world as one float array (see the module docstring for the layout)."""
        state = self._snapshot.copy()
        state[0:ROBOT_FIELDS] = self._robot_state
        for k, box in self._boxes.items():
            state[ROBOT_FIELDS + BODY_FIELDS * k: ROBOT_FIELDS + BODY_FIELDS * (k + 1)] = box
        return state

    # --- floor friction and sleeping boxes ------------------------------------------------
    #
    # A friction motor costs solver time in every step, so a box that is at rest and that
    # neither the robot nor a moving box can reach within a step has its motors off and is not
    # read: nothing can move it. Whether a box is awake is a function of the current state, and
    # `restore` sets every motor, so this hidden state never outlives a step. Only the boxes
    # that something could reach within the step (`_wakeable`) are looked at between sub-steps.

    def _motors(self, k: int, fx: float, fy: float, torque: float):
        pb.setJointMotorControlArray(self._uid[k], (0, 1, 2), pb.VELOCITY_CONTROL,
                                     targetVelocities=(0, 0, 0), forces=(fx, fy, torque),
                                     physicsClientId=self.client)
        self._motors_on[k] = fx != 0.0 or fy != 0.0 or torque != 0.0

    def _apply_floor_friction(self):
        """Coulomb friction on every awake box, opposite its current sliding direction."""
        for k in self._wakeable:
            if self._awake[k]:
                force, torque = self._friction[k]
                vx, vy = self._boxes[k][3:5]
                speed = math.hypot(vx, vy)
                if speed > REST_SPEED:
                    self._motors(k, force * abs(vx) / speed, force * abs(vy) / speed, torque)
                else:
                    self._motors(k, force, force, torque)

    def _read_awake_boxes(self):
        c = self.client
        for k in self._wakeable:
            if self._awake[k]:
                (x, vx, *_), (y, vy, *_), (yaw, wz, *_) = pb.getJointStates(self._uid[k], (0, 1, 2),
                                                                            physicsClientId=c)
                self._boxes[k] = [x, y, yaw, vx, vy, wz]
                self._placed[k] = None

    def _update_awake(self, candidates, settle: bool = True):
        """Wake every box of `candidates` that something could touch in the next step; put the
        others to sleep (at exactly zero velocity, motors off) when `settle` (between sub-steps;
        `restore` sets the boxes itself)."""
        rx, ry = self._robot_state[0:2]
        boxes, reach, robot_reach = self._boxes, self._reach_of, self._robot_reach
        moving = [k for k in candidates if abs(boxes[k][3]) + abs(boxes[k][4]) + abs(boxes[k][5]) > REST_SPEED]
        for k in candidates:
            box = boxes[k]
            x, y = box[0], box[1]
            near = k in moving or (x - rx) ** 2 + (y - ry) ** 2 < (reach[k] + robot_reach) ** 2
            for j in moving:
                if near:
                    break
                near = (x - boxes[j][0]) ** 2 + (y - boxes[j][1]) ** 2 < (reach[k] + reach[j]) ** 2
            if near != self._awake[k]:
                self._awake[k] = near
                if settle and not near:
                    box[3:6] = [0.0, 0.0, 0.0]
                    self._set_joints(self._uid[k], box[:3], box[3:])
                    self._placed[k] = None  # pybullet moves it on until the step ends
                    self._motors(k, 0.0, 0.0, 0.0)

    def _wakeable_boxes(self, horizon: float) -> list[int]:
        """The boxes of the world that the robot or a moving box could come to touch within
        `horizon` seconds: those within reach of what can move, grown by twice as far as it
        moves."""
        rx, ry = self._robot_state[0:2]
        boxes, reach = self._boxes, self._reach_of
        travel = 2 * self.max_speed * horizon + WAKE_MARGIN
        movers = [(rx, ry, self._robot_reach + travel)]
        movers += [(b[0], b[1], reach[k] + travel + 2 * math.hypot(b[3], b[4]) * horizon)
                   for k, b in boxes.items() if self._awake[k]]
        return [k for k, b in boxes.items()
                if self._awake[k] or any((b[0] - x) ** 2 + (b[1] - y) ** 2 < (reach[k] + r) ** 2
                                         for x, y, r in movers)]

    # --- stepping -------------------------------------------------------------------------

    def clamp_force(self, fx: float, fy: float) -> tuple[float, float]:
        """The control force limited to |f| ≤ max_force (direction kept)."""
        norm = math.hypot(fx, fy)
        if norm > self.max_force:
            fx, fy = fx * self.max_force / norm, fy * self.max_force / norm
        return fx, fy

    def _speed_limited(self, fx: float, fy: float) -> tuple[float, float]:
        """The force scaled down so that one free step does not take the robot past max_speed."""
        vx, vy = self._robot_state[2:4]
        k = self.time_step / self.robot_mass
        ax, ay = fx * k, fy * k
        a2 = ax * ax + ay * ay
        if a2 == 0.0 or (vx + ax) ** 2 + (vy + ay) ** 2 <= self.max_speed ** 2:
            return fx, fy
        # largest s in [0, 1] with |v + s·a| ≤ max_speed (0 when already at or beyond it)
        b = vx * ax + vy * ay
        disc = b * b - a2 * (vx * vx + vy * vy - self.max_speed ** 2)
        s = (-b + math.sqrt(disc)) / a2 if disc > 0 else 0.0
        s = min(1.0, max(0.0, s))
        return fx * s, fy * s

    def substep(self, fx: float, fy: float) -> Contacts:
        """One physics step under force (fx, fy) (already clamped); returns what the robot touches.

        Speed: the force is first reduced so the step cannot exceed max_speed on its own, and
        a speed gained anyway (a collision impulse) is cut back to max_speed after the step."""
        c, robot = self.client, self.robot
        self._apply_floor_friction()
        pb.setJointMotorControlArray(robot, (0, 1), pb.TORQUE_CONTROL, forces=self._speed_limited(fx, fy),
                                     physicsClientId=c)
        pb.stepSimulation(physicsClientId=c)
        (x, vx, *_), (y, vy, *_) = pb.getJointStates(robot, (0, 1), physicsClientId=c)
        speed = math.hypot(vx, vy)
        if speed > self.max_speed:
            vx, vy = vx * self.max_speed / speed, vy * self.max_speed / speed
            pb.resetJointState(robot, 0, x, vx, physicsClientId=c)
            pb.resetJointState(robot, 1, y, vy, physicsClientId=c)
        self._robot_state = [x, y, vx, vy]
        self._read_awake_boxes()
        self._update_awake(self._wakeable)
        touched = {pt[2] for pt in pb.getContactPoints(bodyA=robot, physicsClientId=c)}
        return Contacts(fixed=not touched.isdisjoint(self._obstacles),
                        movable=frozenset(self._index_of[u] for u in touched if u in self._index_of))

    def step(self, snapshot: np.ndarray, control, substeps: int) -> StepOutcome:
        """E_{i+1} = PROPAGATOR(E_i, u, Δt): restore `snapshot`, apply `control` (clamped) for
        `substeps` physics steps. Because every step starts from a restore, the world between
        steps is exactly its snapshot: n steps chained are n single steps (which is how OMPL's
        planners propagate, one step per call) and any segmentation replays identically. Stops
        at the first sub-step that touches a fixed body (the snapshot is then None)."""
        self.restore(snapshot, substeps * self.time_step)
        fx, fy = self.clamp_force(*control)
        fx, fy = fx * self.force_scale, fy * self.force_scale
        touched: set[int] = set()
        for _ in range(substeps):
            contacts = self.substep(fx, fy)
            if contacts.fixed:
                return StepOutcome(None, True, frozenset(touched))
            touched |= contacts.movable
        return StepOutcome(self.snapshot(), False, frozenset(touched))

    def propagate(self, snapshot: np.ndarray, control, steps: int, substeps: int = 1) -> list[np.ndarray]:
        """`steps` chained steps without any checking beyond fixed contacts: the snapshots."""
        out = []
        for _ in range(steps):
            outcome = self.step(snapshot, control, substeps)
            if outcome.fixed_contact:
                break
            snapshot = outcome.snapshot
            out.append(snapshot)
        return out


def walls(workspace) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """(centre, half sizes) of the walls the physics puts around `workspace`: what the robot
    must never touch, with the fixed bodies."""
    return wall_boxes(workspace, WALL_THICKNESS)
