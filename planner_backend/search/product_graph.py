"""The high level of Bhatia, Kavraki & Vardi (2010), after OMPL's `ProductGraph` and the
abstraction bookkeeping of its `LTLPlanner`: DiscretePlanning and SelectHighLevelState of
Algorithm 3 (lines 11-12).

A high-level state is a pair (triangle t, automaton state z), numbered `t * num_states + z`.
Moving from triangle t to an adjacent triangle t' whose region letter differs from t's steps
the automaton by that letter; otherwise z stays. (OMPL steps its automaton on every region
change with the proposition valuation of t', relying on self-loops; our automaton reads traces
with consecutive repeats collapsed, so equal letters are no step at all.) Transitions to
rejection, and to automaton states from which acceptance cannot be reached, are not edges.

Weights, as OMPL's LTLPlanner computes them: every high-level state h has
    weight(h) = (motions(h) + 1) · area(t) / (autDistance(z) · (selections(h) + 1)²),
with autDistance = the automaton's letters-to-acceptance, ε when accepting; an edge a → b costs
1 / (weight(a) · weight(b)). The lead is the cheapest path from the start high-level state to an
accepting one. With knowledge, a triangle may cost more (`triangle_cost`, a factor per triangle:
planner_backend/guidance/knowledge.py makes those covered by a box cost what clearing it costs): its area
counts divided by that factor. As OMPL, Dijkstra runs to completion and the cheapest accepting
state is picked (scipy's, on the product graph's edges, found once from the triangle adjacency
and the automaton's transitions; only the costs are new for each lead); accepting states have no
edges out, so a lead ends at the first it reaches. Departure from OMPL, for speed in Python:
- the weighted choice over the available states reads the current weights directly (the set is
  as long as the lead at most), instead of keeping a PDF tree in step with every update.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from itertools import accumulate

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

#: OMPL's `std::numeric_limits<double>::epsilon()` as the distance of accepting states.
ACCEPTING_DISTANCE = np.finfo(float).eps


class ProductGraph:
    """Decomposition × automaton, with the coverage and selection counts of the tree in it."""

    def __init__(self, decomposition, automaton, triangle_cost=None):
        self.decomposition = decomposition
        self.automaton = automaton
        z_count = automaton.num_states
        self.num_states = z_count
        self.accepting = frozenset(automaton.accepting)
        self._label = decomposition.label_index.tolist()
        self._neighbors = decomposition.neighbors
        distance = [automaton.distance[z] for z in range(z_count)]
        live = [d is not None and math.isfinite(d) for d in distance]
        #: next_state[z][k]: the automaton state after reading letter k (decomposition letter
        #: index) in z; -1 for rejection or a state that cannot reach acceptance.
        self.next_state = []
        for z in range(z_count):
            row = []
            for letter in decomposition.letters:
                nz = automaton.step(z, letter)
                row.append(nz if nz is not None and live[nz] else -1)
            self.next_state.append(row)
        self.distance = [d if ok else math.inf for d, ok in zip(distance, live)]
        aut_weight = [max(d, ACCEPTING_DISTANCE) if ok else math.inf for d, ok in zip(distance, live)]
        areas = decomposition.areas.tolist()
        if triangle_cost is not None:  # a triangle that costs c weighs as one of 1/c its area
            areas = [a / c for a, c in zip(areas, triangle_cost)]
        self._area = [a for a in areas for _ in range(z_count)]
        self._aut_weight = aut_weight * len(areas)
        size = len(areas) * z_count
        self._selections = [0] * size
        self._motion_count = [0] * size
        self.weight = [a / w for a, w in zip(self._area, self._aut_weight)]
        self._edges = self._product_edges()
        self._motions: dict[int, list] = {}
        self._motion_weights: dict[int, list[float]] = {}
        self.available: list[int] = []
        self._available_set: set[int] = set()
        self._lead_set: set[int] = set()

    # --- states ---------------------------------------------------------------------------

    def state(self, triangle: int, z: int) -> int:
        return triangle * self.num_states + z

    def split(self, h: int) -> tuple[int, int]:
        """(triangle, automaton state) of high-level state h."""
        return divmod(h, self.num_states)

    def start_state(self, letter_index: int) -> int:
        """The automaton state after the first letter (the start region); -1 when rejected."""
        nz = self.automaton.step(self.automaton.initial, self.decomposition.letters[letter_index])
        return -1 if nz is None or not math.isfinite(self.distance[nz]) else nz

    # --- DiscretePlanning -----------------------------------------------------------------

    def _product_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The edges of the product graph, as the high-level states they join (a, b): from every
        triangle to each neighbour, in every automaton state that is not rejected there, but from
        accepting states (a lead ends at the first it reaches)."""
        z_count = self.num_states
        label = np.asarray(self._label)
        src = np.array([t for t, row in enumerate(self._neighbors) for _ in row], dtype=np.int64)
        dst = np.array([u for row in self._neighbors for u in row], dtype=np.int64)
        step = np.asarray(self.next_state, dtype=np.int64).reshape(z_count, -1)  # (z, letter)
        z = np.arange(z_count)
        same = (label[src] == label[dst])[:, None]
        after = np.where(same, z[None, :], step[:, label[dst]].T)  # (edges, z)
        keep = (after >= 0) & ~np.isin(z, list(self.accepting))[None, :]
        a = (src[:, None] * z_count + z[None, :])[keep]
        b = (dst[:, None] * z_count + after)[keep]
        return a, b

    def lead(self, start: int) -> list[int] | None:
        """The cheapest high-level path from `start` to an accepting state (Dijkstra, scipy's, on
        the product graph with the weights of now), or None when no accepting state can be
        reached. Of accepting states as cheap, the lowest numbered."""
        a, b = self._edges
        size = len(self.weight)
        weight = np.asarray(self.weight)
        graph = csr_matrix((1.0 / (weight[a] * weight[b]), (a, b)), shape=(size, size))
        distances, predecessors = dijkstra(graph, indices=start, return_predecessors=True)
        z = np.arange(size) % self.num_states
        accepting = np.isin(z, list(self.accepting)) & np.isfinite(distances)
        if not accepting.any():
            return None
        best = np.flatnonzero(accepting)
        h = int(best[np.argmin(distances[best])])
        path = []
        while h >= 0:
            path.append(h)
            h = int(predecessors[h]) if h != start else -1
        return path[::-1]

    # --- the tree's coverage of the high level --------------------------------------------

    def _update_weight(self, h: int):
        sel = self._selections[h] + 1
        self.weight[h] = (self._motion_count[h] + 1) * self._area[h] / (self._aut_weight[h] * sel * sel)

    def add_motion(self, h: int, motion) -> None:
        """A tree node now lies in h: h weighs more, and joins the available set when it is on
        the current lead (OMPL's explore)."""
        if h not in self._motions:
            self._motions[h] = []
            self._motion_weights[h] = []
        self._motions[h].append(motion)
        self._motion_weights[h].append(1.0)
        self._motion_count[h] += 1
        self._update_weight(h)
        if h in self._lead_set and h not in self._available_set:
            self.available.append(h)
            self._available_set.add(h)

    def build_available(self, lead: list[int], rng: np.random.Generator) -> None:
        """OMPL's buildAvail: walk the lead from its end and take each state that holds tree
        nodes, stopping after each with probability 1/2."""
        self._lead_set = set(lead)
        self.available = []
        for h in reversed(lead):
            if self._motions.get(h):
                self.available.append(h)
                if rng.random() < 0.5:
                    break
        self._available_set = set(self.available)

    def select_state(self, rng: np.random.Generator) -> int:
        """SelectHighLevelState: an available state drawn by weight; selecting it makes it
        weigh less."""
        avail = self.available
        cumulative = list(accumulate(self.weight[h] for h in avail))
        i = min(bisect_right(cumulative, rng.random() * cumulative[-1]), len(avail) - 1)
        h = avail[i]
        self._selections[h] += 1
        self._update_weight(h)
        return h

    def select_motion(self, rng: np.random.Generator, h: int):
        """A tree node in h, drawn by weight; its weight w becomes w / (w + 1) (OMPL), so nodes
        chosen often are chosen less."""
        weights = self._motion_weights[h]
        cumulative = list(accumulate(weights))
        i = min(bisect_right(cumulative, rng.random() * cumulative[-1]), len(weights) - 1)
        w = weights[i]
        if w > 1e-20:
            weights[i] = w / (w + 1.0)
        return self._motions[h][i]
