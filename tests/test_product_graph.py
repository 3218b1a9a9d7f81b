"""The product graph's lead and its bookkeeping, on a hand-made corridor."""

import numpy as np
import pytest

from kb.ltl import normalize
from kb.scene import scene_from_dict
from planner_backend.search.automaton import build_automaton
from planner_backend.search.decomposition import TriangularDecomposition
from planner_backend.search.product_graph import ProductGraph

START = (2.0, 0.5)


def corridor():
    """A 10 x 1 corridor: region a at the left end, b at the right end, and c across the whole
    width in the middle, so every way from a to b passes through c."""
    scene = scene_from_dict({
        "name": "corridor",
        "workspace": [0, 0, 10, 1],
        "robot": {"model": "car", "radius": 0.0, "start": [*START, 0.0], "max_speed": 0.5},
        "regions": [
            {"name": "a", "polygon": [[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]]},
            {"name": "b", "polygon": [[9.2, 0.2], [9.8, 0.2], [9.8, 0.8], [9.2, 0.8]]},
            {"name": "c", "polygon": [[4.5, 0], [5.5, 0], [5.5, 1], [4.5, 1]]},
        ],
    })
    return scene, TriangularDecomposition(scene, max_area=0.1)


def graph_for(formula):
    scene, decomposition = corridor()
    automaton = build_automaton(normalize(formula), scene.proposition_names)
    return ProductGraph(decomposition, automaton), decomposition, automaton


def start_state(graph, decomposition):
    t = decomposition.locate(*START)
    z = graph.start_state(decomposition.label_index[t])
    return graph.state(t, z)


def collapsed(letters):
    out = []
    for letter in letters:
        if not out or out[-1] != letter:
            out.append(letter)
    return out


def test_the_lead_goes_to_b_then_back_to_a_through_c():
    graph, decomposition, automaton = graph_for("F (b & F a)")
    start = start_state(graph, decomposition)
    lead = graph.lead(start)
    assert lead[0] == start
    triangles = [graph.split(h)[0] for h in lead]
    states = [graph.split(h)[1] for h in lead]
    for (t1, z1), (t2, z2) in zip(map(graph.split, lead), map(graph.split, lead[1:])):
        assert t2 in decomposition.neighbors[t1]
        l1, l2 = decomposition.labels[t1], decomposition.labels[t2]
        assert z2 == (z1 if l1 == l2 else automaton.step(z1, l2))
    assert states[-1] in automaton.accepting
    assert not any(z in automaton.accepting for z in states[:-1])
    assert collapsed(decomposition.labels[t] for t in triangles) == ["", "c", "", "b", "", "c", "", "a"]


def test_no_lead_when_the_only_way_is_forbidden():
    graph, decomposition, _ = graph_for("F b & G !c")
    assert graph.lead(start_state(graph, decomposition)) is None
    graph, decomposition, _ = graph_for("F a & G !c")
    assert graph.lead(start_state(graph, decomposition)) is not None


def test_a_start_in_a_forbidden_region_is_rejected():
    graph, decomposition, _ = graph_for("F a & G !c")
    inside_c = decomposition.locate(5.0, 0.5)
    assert graph.start_state(decomposition.label_index[inside_c]) == -1


def test_coverage_and_selection_move_the_weights_as_ompl_does():
    graph, decomposition, automaton = graph_for("F (b & F a)")
    start = start_state(graph, decomposition)
    t, z = graph.split(start)
    fresh = graph.weight[start]
    assert fresh == pytest.approx(decomposition.areas[t] / automaton.distance[z])
    graph.add_motion(start, "node-0")
    graph.add_motion(start, "node-1")
    assert graph.weight[start] == pytest.approx(3 * fresh)  # (motions + 1) · area / distance
    rng = np.random.default_rng(0)
    graph.build_available(graph.lead(start), rng)
    assert graph.available == [start]  # the only lead state that holds nodes
    assert graph.select_state(rng) == start
    assert graph.weight[start] == pytest.approx(3 * fresh / 4)  # / (selections + 1)²
    picks = [graph.select_motion(rng, start) for _ in range(200)]
    assert set(picks) == {"node-0", "node-1"}


def test_selection_makes_a_covered_detour_cheaper_than_a_fresh_one():
    graph, decomposition, _ = graph_for("F b")
    start = start_state(graph, decomposition)
    lead = graph.lead(start)
    middle = lead[len(lead) // 2]
    cost = sum(1 / (graph.weight[a] * graph.weight[b]) for a, b in zip(lead, lead[1:]))
    for _ in range(20):
        graph.add_motion(middle, None)
    cheaper = sum(1 / (graph.weight[a] * graph.weight[b]) for a, b in zip(lead, lead[1:]))
    assert cheaper < cost
    assert middle in graph.lead(start)
