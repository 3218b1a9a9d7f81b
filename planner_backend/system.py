"""The two small interfaces between the LTL planner and everything else.

The planner never touches the simulator or the knowledge base: it gets a `System` (propagate,
validity, sampling; pybullet-planning style) and, through the system, a `KnowledgeBase`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

#: A snapshot of the world E = robot state + body states; opaque to the planner, immutable,
#: cheap to keep in every tree node (for pybullet: one small float array, not a saveState).
WorldState = Any
Control = tuple[float, ...]


@dataclass
class StepResult:
    """What one call of `System.propagate` produced: the valid states reached, one per step,
    and why it stopped early (None when all steps were valid)."""

    states: list[WorldState]
    stopped: str | None = None
    pushes: int = 0  # steps in which the robot moved a body
    kb_queries: int = 0  # knowledge-base calls made while propagating


class System(Protocol):
    """A controllable robot in a world: the planner's whole view of the physics."""

    dt: float  # seconds per propagation step
    min_steps: int
    max_steps: int
    #: (low, high) per control dimension; needed only by OMPL's planners (ompl_planners.py),
    #: whose control space samples uniformly in this box.
    control_bounds: tuple[Sequence[float], Sequence[float]]

    def start(self) -> WorldState:
        """E_init."""

    def position(self, state: WorldState) -> tuple[float, float]:
        """The robot's reference point, which decides the propositional region it is in."""

    def sample_control(self, rng: np.random.Generator, state: WorldState,
                       toward: tuple[float, float] | None = None) -> Control:
        """A control in the control space; with `toward`, biased to move the robot there."""

    def propagate(self, state: WorldState, control: Control, steps: int) -> StepResult:
        """Apply `control` for up to `steps` steps of `dt` from `state` (PROPAGATOR), checking
        every new state (VALIDITYCHECKER) and updating knowledge (INFERENCE) as it goes."""


class KnowledgeBase(Protocol):
    """The knowledge service as the planner and the HTTP API see it; the in-process one
    (`kb.local.LocalKnowledgeBase`) and the HTTP client (`kb.remote.RemoteKnowledgeBase`)
    answer identically. States are `{"robot": [x, y, yaw], "bodies": {name: [x, y, yaw]}}`."""

    def load(self, scene) -> str:
        """Load a `kb.scene.Scene` (OntologyFormulation); returns its scene id."""

    def evaluate(self, scene_id: str, formula: str | None = None) -> dict:
        """Algorithm 2 as `ontoplan evaluate --json` prints it."""

    def inference(self, scene_id: str, state: dict, previous: dict | None = None,
                  focus: Sequence[str] | None = None) -> dict:
        """INFERENCE: the instantiated knowledge for `state` (and its changes since `previous`),
        of the bodies named in `focus` only when given."""

    def validity(self, scene_id: str, state: dict, contacts: Sequence[str]) -> dict:
        """The knowledge part of VALIDITYCHECKER: `{"valid": bool, "violations": [...]}`."""

    def validity_batch(self, scene_id: str, checks: Sequence[tuple[dict, Sequence[str]]]) -> list[dict]:
        """`validity` for each `(state, contacts)`, answered at once (one query, one round trip)."""

    def normal_form(self, formula: str, propositions: Sequence[str] | None = None) -> tuple:
        """The negation normal form of a co-safe `formula` as a kb.ltl AST (what the automaton is
        built from); FormulaError naming the position of what breaks co-safety or, with
        `propositions`, of a proposition not among them."""

    def constants(self) -> dict:
        """The rule base's constants that the planner's own geometry (kb/planar.py) takes from
        it: `contact_slop` (m), `contact_wedge` (m), `mregion_depth_radii` (an mRegion's depth
        in robot radii)."""


def knowledge_base(kb: KnowledgeBase | None) -> KnowledgeBase:
    """`kb`, or when None the in-process knowledge base (which starts SWI-Prolog): the planner
    asks its knowledge base for everything the rule base knows, so with a service it needs none."""
    if kb is not None:
        return kb
    from kb.local import LocalKnowledgeBase

    return LocalKnowledgeBase()


@dataclass
class PlanStats:
    """Counters reported with every plan."""

    iterations: int = 0
    tree_size: int = 0
    kb_queries: int = 0
    pushes: int = 0
    extra: dict = field(default_factory=dict)
