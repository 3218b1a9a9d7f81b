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
  The probability is chosen per robot model by measurement (BENCHMARKS.md, section 1).
- Manoeuvres (knowledge mode only, planner_backend/guidance/knowledge.py): a `guide` may propose, for the
  node being expanded and the lead's passage ahead of it, a closed-loop sequence of controls
  instead of one sampled control; each of them is propagated and added like any other. A
  manoeuvre that brings the tree closer to acceptance than it was ends the round: the next lead
  starts from the world it changed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from planner_backend.search.product_graph import ProductGraph
from planner_backend.system import PlanStats

#: Expansions between two leads (one exploration round).
ROUND_EXPANSIONS = 200
#: Seconds between two progress reports.
PROGRESS_PERIOD = 0.5
#: Manoeuvres run one after the other from where the last ended, at most (knowledge mode).
CHAIN = 4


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


@dataclass(slots=True)
class Node:
    """A tree node (OMPL's Motion): the world state, the node it was reached from by applying
    `control` for `steps` steps, the automaton state and triangle there, the propagation it came
    from (nodes of one propagation share one number) and the pushing steps booked on it."""

    state: object
    parent: int
    control: object
    steps: int
    z: int
    triangle: int
    propagation: int
    pushes: int = 0


class LTLPlanner:
    """The tree planner. `automaton` is `planner_backend.search.automaton.Automaton` (or anything with
    `initial`, `accepting`, `num_states`, `step(state, letter)`, `distance[state]`).
    `triangle_cost` (a factor per triangle) and `guide` (with `propose(rng, state, passage,
    draw=True)`, giving a manoeuvre with `next_control(state)` and `done_what_meant`, or None)
    are what knowledge adds, see planner_backend/guidance/knowledge.py."""

    def __init__(self, system, decomposition, automaton, rng: np.random.Generator | None = None,
                 seed: int = 0, progress: Callable[[dict], None] | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 directed_probability: float = 0.5, triangle_cost=None, guide=None):
        self.system = system
        self.decomposition = decomposition
        self.graph = ProductGraph(decomposition, automaton, triangle_cost)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.progress = progress
        self.should_stop = should_stop
        self.directed_probability = directed_probability
        self.guide = guide
        self.stats = PlanStats()
        self.nodes: list[Node] = []
        self.node_distance_min = float("inf")
        self.propagations = 0

    # --- the tree -------------------------------------------------------------------------

    def _add_node(self, state, parent, control, steps, z, triangle, propagation, pushes=0) -> int:
        n = len(self.nodes)
        self.nodes.append(Node(state, parent, control, steps, z, triangle, propagation, pushes))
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
        self._deadline = deadline
        next_report = begin + PROGRESS_PERIOD
        while True:
            lead = graph.lead(start_h)
            if lead is None:
                return self._unsolved(begin, "unreachable")
            graph.build_available(lead, rng)
            next_on_lead = {h: lead[i + 1] for i, h in enumerate(lead[:-1])}
            passages = _Passages(lead, graph.num_states)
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
                state = self.nodes[node].state
                if self.guide is not None and h in next_on_lead:
                    manoeuvre = self.guide.propose(rng, state, passages.ahead_of(h))
                    if manoeuvre is not None:
                        closest = self.node_distance_min
                        solved = self._follow_through(node, manoeuvre, labels, passages)
                        if solved is not None:
                            return self._solution(begin, solved)
                        if self.node_distance_min < closest:
                            break  # a step of the task done: lead again from what it changed
                        continue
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
                self.propagations += 1
                solved, _ = self._extend(node, control, result, self.propagations, labels)
                if solved is not None:
                    return self._solution(begin, solved)

    def _follow_through(self, node: int, manoeuvre, labels, passages) -> int | None:
        """Run a manoeuvre from `node` and, while each one does what it meant to without bringing
        the tree closer to acceptance, the next the guide proposes from where it ended (at most
        CHAIN in all): the way on from a cleared door is through it. Returns the accepting node
        if one is reached."""
        closest = self.node_distance_min
        for _ in range(CHAIN):
            solved, node = self._follow(node, manoeuvre, labels)
            if solved is not None or node is None or not manoeuvre.done_what_meant:
                return solved
            last = self.nodes[node]
            h = self.graph.state(last.triangle, last.z)
            if self.node_distance_min < closest or h not in passages.position:
                return None
            manoeuvre = self.guide.propose(self.rng, last.state, passages.ahead_of(h), draw=False)
            if manoeuvre is None:
                return None
        return None

    def _follow(self, node: int, manoeuvre, labels):
        """Run a manoeuvre from `node`, one control at a time, each propagated, checked and added
        to the tree as any sampled control: (the accepting node if one is reached, the node the
        manoeuvre ended in or None when it was cut short). It ends when the manoeuvre does, when a
        step is invalid or leaves the lead's automaton states, and at the time limit."""
        system, stats = self.system, self.stats
        state = self.nodes[node].state
        while time.perf_counter() < self._deadline:
            control = manoeuvre.next_control(state)
            if control is None:
                return None, node
            result = system.propagate(state, control, 1)
            stats.kb_queries += result.kb_queries
            stats.pushes += result.pushes
            if not result.states:
                return None, None
            self.propagations += 1
            solved, node = self._extend(node, control, result, self.propagations, labels)
            if solved is not None or node is None or result.stopped is not None:
                return solved, None
            state = result.states[-1]
        return None, None

    def _extend(self, parent: int, control, result, propagation: int, labels):
        """Add the nodes of one propagation below `parent` (UpdateHighLevelState, UpdateTree,
        GetAutomatonState): (the accepting node if one is reached, the node of the
        propagation's last state if every state was taken, else None). The propagation's pushes
        are booked on its first node, which every path through its nodes contains."""
        system, locate, graph = self.system, self.decomposition.locate, self.graph
        z, triangle = self.nodes[parent].z, self.nodes[parent].triangle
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
                    return parent, parent
            z, triangle, letter = new_z, t, labels[t]
        if valid > kept:
            parent = self._add_node(result.states[valid - 1], parent, control, valid - kept, z,
                                    triangle, propagation, pushes)
        return None, (parent if valid == len(result.states) else None)

    # --- results --------------------------------------------------------------------------

    def _report(self, elapsed: float, lead: list[int]):
        letters = self.decomposition.letters
        labels = self.decomposition.label_index
        trace = []
        for h in lead:
            letter = letters[labels[h // self.graph.num_states]]
            if not trace or trace[-1] != letter:
                trace.append(letter)
        self.progress({"elapsed": elapsed, "tree_size": len(self.nodes), "lead": trace,
                       "distance": self.node_distance_min})

    def _finish(self, begin: float, result: PlanResult) -> PlanResult:
        self.stats.tree_size = len(self.nodes)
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
            path.append(self.nodes[n])
            n = self.nodes[n].parent
        path.reverse()
        letters, labels = self.decomposition.letters, self.decomposition.label_index
        result = PlanResult(solved=True, planning_time=0.0, states=[path[0].state])
        trace = [letters[labels[path[0].triangle]]]
        zs = [path[0].z]
        previous_propagation = None
        for node in path[1:]:
            if node.propagation == previous_propagation:
                result.steps[-1] += node.steps
                result.states[-1] = node.state
            else:
                result.controls.append(node.control)
                result.steps.append(node.steps)
                result.states.append(node.state)
            result.pushes += node.pushes
            previous_propagation = node.propagation
            letter = letters[labels[node.triangle]]
            if letter != trace[-1]:
                trace.append(letter)
                zs.append(node.z)
        result.durations = [s * self.system.dt for s in result.steps]
        result.trace = trace
        result.automaton_states = zs
        return self._finish(begin, result)


class _Passages:
    """The lead's passage ahead of each of its high-level states: the triangles from that state's
    own to where the automaton next changes state (that one included), made when first asked."""

    def __init__(self, lead: list[int], num_states: int):
        self.lead = lead
        self.num_states = num_states
        self.position = {h: i for i, h in enumerate(lead)}
        self.found: dict[int, list[int]] = {}

    def ahead_of(self, h: int) -> list[int]:
        passage = self.found.get(h)
        if passage is None:
            z = h % self.num_states
            passage = []
            for later in self.lead[self.position[h]:]:
                passage.append(later // self.num_states)
                if later % self.num_states != z:
                    break
            self.found[h] = passage
        return passage
