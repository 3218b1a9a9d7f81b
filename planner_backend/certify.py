"""Certification by replay: is a returned trajectory really a solution of φ?

The trajectory's controls are replayed from E_init in a fresh simulation (a new pybullet world for
the sphere, a new car), with the same segmentation the planner propagated them in; propagation is
pure, so a true solution reproduces itself exactly. The replay checks only what no knowledge can
excuse (touching a fixed body, leaving the workspace); the trace of the replayed reference points
(regions of the scene's polygons, consecutive repeats collapsed) must then be accepted by the
automaton of the original formula φ, not of its simplification ψ, whose normal form the
knowledge base gives (in-process, or the service of a planner on another machine).
"""

from __future__ import annotations

from typing import Sequence

from kb.planar import RegionLetters
from kb.scene import Scene
from planner_backend.search.automaton import build_automaton
from planner_backend.system import KnowledgeBase, knowledge_base


def replay_system(scene: Scene):
    """A fresh, knowledge-free system for `scene`'s robot."""
    if scene.robot.model == "car":
        from planner_backend.robots.car import CarSystem

        return CarSystem(scene)
    from planner_backend.robots.push_system import PushSystem

    return PushSystem(scene, None, None, knowledge=False)


def collapse(letters: Sequence[str]) -> list[str]:
    """A trace: consecutive repeats removed."""
    trace: list[str] = []
    for letter in letters:
        if not trace or trace[-1] != letter:
            trace.append(letter)
    return trace


def accepts(formula: str, scene: Scene, trace: Sequence[str], kb: KnowledgeBase | None = None) -> bool:
    """Whether the automaton of `formula` over all region letters accepts `trace`."""
    return build_automaton(knowledge_base(kb).normal_form(formula), scene.proposition_names).accepts(trace)


def certify(scene: Scene, controls: Sequence, steps: Sequence[int], formula: str,
            system=None, trace_prefix: Sequence[str] = (),
            kb: KnowledgeBase | None = None) -> tuple[bool, list[str], list]:
    """Replay `controls[i]` for `steps[i]` steps from E_init; return `(certified, trace, states)`,
    `states` being E_init and every replayed step (up to where the replay became invalid).
    With `trace_prefix` (the letters read before E_init, its own region last) the formula is
    judged on the prefix followed by the replay's trace; `trace` is the replay's. `kb` gives the
    formula's normal form (default: the in-process knowledge base)."""
    if len(controls) != len(steps):
        raise ValueError("one step count per control is needed")
    owned = system is None
    system = replay_system(scene) if owned else system
    try:
        return _replay(scene, controls, steps, formula, system, trace_prefix, kb)
    finally:
        if owned and hasattr(system, "close"):
            system.close()


def _replay(scene, controls, steps, formula, system, trace_prefix, kb):
    state = system.start()
    states = [state]
    complete = True
    for control, n in zip(controls, steps):
        result = system.propagate(state, tuple(control), int(n))
        states.extend(result.states)
        if result.stopped is not None or len(result.states) != n:
            complete = False
            break
        state = result.states[-1]
    trace = collapse(RegionLetters(scene.regions).of([system.position(s) for s in states]))
    return complete and accepts(formula, scene, collapse([*trace_prefix, *trace]), kb), trace, states
