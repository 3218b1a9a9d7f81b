"""What the knowledge adds to planning beyond pruning contacts (knowledge mode only).

The paper's κ only prunes: VALIDITYCHECKER refuses a contact from outside an active mRegion. The
rule base knows more (prolog_rules/push_effects.pl): which bodies no push can move, how far each
push carries a body, which pushes are useful. `KnowledgeGuidance` turns that, read from Evaluate's
knowledge of E_init, into two things the planner uses (beyond the paper and Bhatia et al. 2010):

- a knowledge-aware lead: the bodies the rule base classifies as fixed for this robot (too heavy,
  jammed) are obstacles of the decomposition, grown by the robot's radius (the space they keep
  its centre out of: no gap beside them too narrow for the robot stays a passage), and the
  triangles a movable body covers at E_init cost more, by how hard it is to clear and how much of
  the triangle it covers: the friction force to overcome against the robot's force bound
  (μ·m·g / F_max) times how far it must go to leave its own footprint, in robot diameters,
  beyond one. The lead then prefers an open door to a blocked one and a light box to a heavy one;
- manoeuvres (planner_backend/guidance/manoeuvres.py): knowledge-guided control sampling, SampleControlAndSteps
  informed by κ: where a movable body blocks the lead, push it out of the way (where to stand,
  which way, how far: push effects); where none does, follow the lead clear of every body, since
  κ allows no contact outside an mRegion.

`--no-knowledge` uses none of this: it is the paper's planner with κ removed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from kb.scene import Scene
from planner_backend.guidance.manoeuvres import PushManoeuvres

#: How many times its own area a triangle covered by a box costs per unit of clearing effort.
PUSH_COST = 4.0


@dataclass(frozen=True)
class KnowledgeGuidance:
    """`obstacles`: footprints of the movable bodies this robot cannot move, grown by its radius
    (what they keep the robot's centre out of); `pushable` the names
    of those it can, `outlines` their footprints at E_init and `efforts` how hard each is to
    clear (see the module docstring), in the same order; `constants` the rule base's
    (KnowledgeBase.constants)."""

    scene: Scene
    obstacles: tuple
    pushable: tuple[str, ...]
    outlines: tuple
    efforts: tuple[float, ...]
    constants: dict

    def triangle_cost(self, decomposition) -> list[float]:
        """Per triangle of `decomposition`: 1 + PUSH_COST × the sum, over the pushable bodies, of
        a body's effort times the fraction of the triangle its footprint covers."""
        triangles = [shapely.Polygon(t) for t in decomposition.vertices]
        cost = np.ones(len(triangles))
        tree = shapely.STRtree(triangles)
        for outline, effort in zip(self.outlines, self.efforts):
            for t in tree.query(outline, predicate="intersects"):
                cost[t] += PUSH_COST * effort * triangles[t].intersection(outline).area / triangles[t].area
        return cost.tolist()

    def manoeuvres(self, system, decomposition) -> PushManoeuvres:
        """The push manoeuvres of `system` over the decomposition's triangles; the obstacles they
        steer around are the fixed bodies and these obstacles."""
        fixed = [b.box.corners() for b in self.scene.bodies if not b.movable or b.name not in self.pushable]
        return PushManoeuvres(system, decomposition.vertices, self.pushable, fixed, self.constants["contact_slop"])


def knowledge_guidance(scene: Scene, bodies: dict, constants: dict) -> KnowledgeGuidance:
    """The guidance of `scene` from the knowledge of its E_init (`bodies` as Evaluate gives them)
    and the rule base's `constants` (KnowledgeBase.constants)."""
    diameter = 2 * scene.robot.radius
    obstacles, pushable, outlines, efforts = [], [], [], []
    for body in scene.movable_bodies:
        knowledge = bodies[body.name]
        footprint = body.box.footprint()
        if knowledge["class"] == "FixedBody":
            obstacles.append(footprint.buffer(scene.robot.radius, quad_segs=2))
            continue
        sx, sy = body.box.size
        extents = [sx if m["direction"][1] == "x" else sy for m in knowledge["mregions"] if m["useful"]]
        clearing = min(extents) if extents else 2 * max(sx, sy)
        force = scene.friction_force(body) / scene.robot.max_force
        pushable.append(body.name)
        outlines.append(footprint)
        efforts.append(force * (1.0 + clearing / diameter))
    return KnowledgeGuidance(scene, tuple(obstacles), tuple(pushable), tuple(outlines), tuple(efforts), constants)
