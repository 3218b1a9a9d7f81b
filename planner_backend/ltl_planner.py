"""Algorithm 3, lines 10-27: the sampling-based LTL tree planner over any `System`.

The loop is OMPL's LTLPlanner (Bhatia, Kavraki & Vardi 2010): compute a lead in the product
graph, build the available set from it, then explore a short round: select a high-level state,
a tree node in it, sample a control and a step count, propagate, and add what was reached.
The automaton is stepped on every propagated state whose region letter differs from the one
before (traces collapse repeats); a step to rejection discards the rest of that propagation, and
the first accepting state ends planning.

Departures from OMPL, and why:
- Rounds are a fixed number of expansions (`ROUND_EXPANSIONS`), not a fixed time (OMPL: 0.5 s),
  so that a run is a function of its seed alone; the time limit only cuts it short.
- Tree nodes. OMPL keeps the last state of each propagation, the paper (line 21) every step.
  Here a node is kept at the last valid step and wherever the high-level state changes on the
  way, so every high-level state a propagation passed through can be extended later, while the
  tree (and the world snapshots it holds) stays small. The solution merges nodes of one
  propagation back into one control.
- Directed sampling. With probability `directed_probability` the control is sampled toward the
  centroid of the next triangle on the lead after the selected high-level state
  (`System.sample_control(..., toward=...)`), otherwise uniformly, as OMPL always does.
  Following the lead is what the lead is for; uniform controls alone make slow progress with
  few, expensive propagations (physics), and the uniform share keeps every control reachable.
  The probability is the system's (`System.directed_probability`), chosen by measurement
  (BENCHMARKS.md §1): 0.9 for the kinematic car, whose lead is a reliable straight-line guide;
  0.5 for the pushing robot, where a box in the way needs exploration around it as much as a
  push ahead (with knowledge, medians at 0.9 / 0.5: A 4.4 / 3.0 s, B 1.7 / 0.8 s, 16 rooms
  68 / 65 s; 0.3 was slower on the generated scenes).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from planner_backend.product_graph import ProductGraph
from planner_backend.system import PlanStats

#: Expansions between two leads (one exploration round).
ROUND_EXPANSIONS = 200
#: Seconds between two progress reports.
PROGRESS_PERIOD = 0.5


@dataclass
class PlanResult:
    """What `LTLPlanner.solve` found. The trajectory is `states[0]` (E_init) followed by
    `controls[i]` applied for `steps[i]` steps (`durations[i]` seconds) reaching `states[i+1]`;
    `trace` is its region letters (repeats collapsed), `automaton_states` the automaton state
    after each letter. `reason` says why it is unsolved: "timeout", "stopped", "start-invalid",
    "start-rejected" (the start region already violates the formula) or "unreachable" (no
    accepting high-level state can be reached in the decomposition)."""

    solved: bool
    planning_time: float
    controls: list = field(default_factory=list)
    steps: list[int] = field(default_factory=list)
    durations: list[float] = field(default_factory=list)
    states: list = field(default_factory=list)
    trace: list[str] = field(default_factory=list)
    automaton_states: list[int] = field(default_factory=list)
    pushes: int = 0  # in the propagations the solution is made of
    stats: PlanStats = field(default_factory=PlanStats)
    reason: str | None = None


class LTLPlanner:
    """The tree planner. `automaton` is `planner_backend.automaton.Automaton` (or anything with
    `initial`, `accepting`, `num_states`, `step(state, letter)`, `distance[state]`)."""

    def __init__(self, system, decomposition, automaton, rng: np.random.Generator | None = None,
                 seed: int = 0, progress: Callable[[dict], None] | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 directed_probability: float | None = None):
        self.system = system
        self.decomposition = decomposition
        self.graph = ProductGraph(decomposition, automaton)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.progress = progress
        self.should_stop = should_stop
        self.directed_probability = (system.directed_probability if directed_probability is None
                                     else directed_probability)
        self.stats = PlanStats()
        # the tree, one entry per node in each list
        self.node_state: list = []
        self.node_parent: list[int] = []
        self.node_control: list = []
        self.node_steps: list[int] = []
        self.node_z: list[int] = []
        self.node_triangle: list[int] = []
        self.node_propagation: list[int] = []  # nodes of one propagation share one number
        self.node_pushes: list[int] = []
        self.node_distance_min = float("inf")

    # --- the tree -------------------------------------------------------------------------

    def _add_node(self, state, parent, control, steps, z, triangle, propagation, pushes=0) -> int:
        n = len(self.node_state)
        self.node_state.append(state)
        self.node_parent.append(parent)
        self.node_control.append(control)
        self.node_steps.append(steps)
        self.node_z.append(z)
        self.node_triangle.append(triangle)
        self.node_propagation.append(propagation)
        self.node_pushes.append(pushes)
        self.node_distance_min = min(self.node_distance_min, self.graph.distance[z])
        self.graph.add_motion(self.graph.state(triangle, z), n)
        return n

    # --- planning -------------------------------------------------------------------------

    def solve(self, time_limit: float) -> PlanResult:
        begin = time.perf_counter()
        deadline = begin + time_limit
        system, decomposition, graph, rng = self.system, self.decomposition, self.graph, self.rng
        labels = decomposition.label_index.tolist()
        accepting = graph.accepting

        start = system.start()
        triangle = decomposition.locate(*system.position(start))
        if triangle < 0:
            return self._unsolved(begin, "start-invalid")
        z = graph.start_state(labels[triangle])
        if z < 0:
            return self._unsolved(begin, "start-rejected")
        root = self._add_node(start, -1, None, 0, z, triangle, -1)
        if z in accepting:
            return self._solution(begin, root)
        start_h = graph.state(triangle, z)

        centroids = decomposition.centroids.tolist()
        min_steps, max_steps = system.min_steps, system.max_steps
        stats = self.stats
        next_report = begin + PROGRESS_PERIOD
        propagation = 0
        while True:
            lead = graph.lead(start_h)
            if lead is None:
                return self._unsolved(begin, "unreachable")
            graph.build_available(lead, rng)
            next_on_lead = {h: lead[i + 1] for i, h in enumerate(lead[:-1])}
            for _ in range(ROUND_EXPANSIONS):
                now = time.perf_counter()
                if now >= deadline:
                    return self._unsolved(begin, "timeout")
                if self.should_stop is not None and self.should_stop():
                    return self._unsolved(begin, "stopped")
                if self.progress is not None and now >= next_report:
                    next_report = now + PROGRESS_PERIOD
                    self._report(now - begin, lead)
                stats.iterations += 1

                h = graph.select_state(rng)
                node = graph.select_motion(rng, h)
                state = self.node_state[node]
                toward = None
                if h in next_on_lead and rng.random() < self.directed_probability:
                    toward = centroids[next_on_lead[h] // graph.num_states]
                control = system.sample_control(rng, state, toward)
                steps = int(rng.integers(min_steps, max_steps + 1))
                result = system.propagate(state, control, steps)
                stats.kb_queries += result.kb_queries
                stats.pushes += result.pushes
                if len(result.states) < min_steps:
                    continue
                propagation += 1
                solved = self._extend(node, control, result, propagation, labels)
                if solved is not None:
                    return self._solution(begin, solved)

    def _extend(self, parent: int, control, result, propagation: int, labels) -> int | None:
        """Add the nodes of one propagation below `parent` (UpdateHighLevelState, UpdateTree,
        GetAutomatonState); return the accepting node if one is reached. The propagation's
        pushes are booked on its first node, which every path through its nodes contains."""
        system, locate, graph = self.system, self.decomposition.locate, self.graph
        z, triangle = self.node_z[parent], self.node_triangle[parent]
        letter = labels[triangle]
        accepting, next_state = graph.accepting, graph.next_state
        pushes = result.pushes
        kept = valid = 0  # steps up to the newest node; steps that passed
        for k, state in enumerate(result.states, start=1):
            x, y = system.position(state)
            t = locate(x, y, triangle)
            if t < 0:  # the system let the robot leave the free space: treat as invalid
                break
            new_z = z if labels[t] == letter else next_state[z][labels[t]]
            if new_z < 0:  # rejection: the rest of this propagation is discarded
                break
            valid = k
            if t != triangle or new_z != z:
                parent = self._add_node(state, parent, control, k - kept, new_z, t, propagation, pushes)
                kept, pushes = k, 0
                if new_z in accepting:
                    return parent
            z, triangle, letter = new_z, t, labels[t]
        if valid > kept:
            self._add_node(result.states[valid - 1], parent, control, valid - kept, z, triangle,
                           propagation, pushes)
        return None

    # --- results --------------------------------------------------------------------------

    def _report(self, elapsed: float, lead: list[int]):
        letters = self.decomposition.letters
        labels = self.decomposition.label_index
        trace = []
        for h in lead:
            letter = letters[labels[h // self.graph.num_states]]
            if not trace or trace[-1] != letter:
                trace.append(letter)
        self.progress({"elapsed": elapsed, "tree_size": len(self.node_state), "lead": trace,
                       "distance": self.node_distance_min})

    def _finish(self, begin: float, result: PlanResult) -> PlanResult:
        self.stats.tree_size = len(self.node_state)
        result.stats = self.stats
        result.planning_time = time.perf_counter() - begin
        return result

    def _unsolved(self, begin: float, reason: str) -> PlanResult:
        return self._finish(begin, PlanResult(solved=False, planning_time=0.0, reason=reason))

    def _solution(self, begin: float, goal: int) -> PlanResult:
        """RetrieveTrajectory: the root-to-goal path, one control per propagation."""
        path = []
        n = goal
        while n >= 0:
            path.append(n)
            n = self.node_parent[n]
        path.reverse()
        letters, labels = self.decomposition.letters, self.decomposition.label_index
        result = PlanResult(solved=True, planning_time=0.0, states=[self.node_state[path[0]]])
        trace = [letters[labels[self.node_triangle[path[0]]]]]
        zs = [self.node_z[path[0]]]
        previous_propagation = None
        for n in path[1:]:
            if self.node_propagation[n] == previous_propagation:
                result.steps[-1] += self.node_steps[n]
                result.states[-1] = self.node_state[n]
            else:
                result.controls.append(self.node_control[n])
                result.steps.append(self.node_steps[n])
                result.states.append(self.node_state[n])
            result.pushes += self.node_pushes[n]
            previous_propagation = self.node_propagation[n]
            letter = letters[labels[self.node_triangle[n]]]
            if letter != trace[-1]:
                trace.append(letter)
                zs.append(self.node_z[n])
        result.durations = [s * self.system.dt for s in result.steps]
        result.trace = trace
        result.automaton_states = zs
        return self._finish(begin, result)
