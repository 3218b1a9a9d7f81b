"""The progression automaton: shapes of the paper's tasks, rejection by missing transitions,
stuttering, minimality, distances, JSON/DOT, and `ontoplan automaton`."""

import itertools
import json

import pytest

from kb import ltl
from ontoplan.cli import main
from planner_backend.search.automaton import build_automaton


def automaton(text, letters=()):
    return build_automaton(ltl.normalize(text), letters)


def distinguishable(a, s, t) -> bool:
    """Whether some word leads exactly one of s, t to acceptance (product search)."""
    seen, frontier = {(s, t)}, [(s, t)]
    while frontier:
        x, y = frontier.pop()
        if (x in a.accepting) != (y in a.accepting):
            return True
        for letter in a.letters:
            nx = None if x is None else a.step(x, letter)
            ny = None if y is None else a.step(y, letter)
            if (nx, ny) not in seen and (nx, ny) != (None, None):
                seen.add((nx, ny))
                frontier.append((nx, ny))
    return False


def test_sequence_is_a_chain_with_decreasing_distance():
    a = automaton("F (p1 & F (p2 & F p4))", ["p3"])
    assert a.num_states == 4 and a.letters == ("", "p1", "p2", "p3", "p4")
    assert a.distance == [3, 2, 1, 0]
    assert a.accepts(["", "p1", "p3", "p2", "", "p4"])
    assert not a.accepts(["p2", "p1", "p4"])
    assert a.run(["p1", "p2"]) == 2 and a.distance[2] == 1


def test_coverage_has_one_state_per_visited_subset():
    a = automaton("F p1 & F p2 & F p3")
    assert a.num_states == 8 and len(a.accepting) == 1
    for order in itertools.permutations(["p1", "p2", "p3"]):
        assert a.accepts(["", *order])
    assert a.distance[a.initial] == 3


def test_ten_proposition_coverage_has_1024_states():
    a = automaton(" & ".join(f"F p{i}" for i in range(10)))
    assert a.num_states == 1024
    assert a.distance[a.initial] == 10


def test_disjunction_and_paper_simplified_formula():
    assert automaton("F p1 | F p2 | F p3").num_states == 2
    a = automaton("F p1 | (F p2 & F p3)")
    assert a.accepts(["p3", "p2"]) and a.accepts(["p1"]) and not a.accepts(["p2", ""])


def test_safety_conjunct_rejects_by_missing_transition():
    a = automaton("F p1 & G !p3")
    assert a.step(a.initial, "p3") is None
    after = a.run(["", "p1"])
    assert after in a.accepting and a.step(after, "p3") is None
    assert [t for t in a.transitions if t[1] == "p3"] == []


def test_next_is_the_next_region_and_repeats_leave_the_state():
    a = automaton("p1 & X p2")
    assert a.accepts(["p1", "p1", "p1", "p2"])
    assert not a.accepts(["p1", "", "p2"])
    assert not a.accepts(["p1"])
    for source, letter, target in a.transitions:
        if source != a.initial:
            into = {l for s, l, t in a.transitions if t == source and s != source}
            if into == {letter}:  # every way into `source` reads `letter`: a repeat stays
                assert target == source


def test_x_true_needs_a_second_region():
    assert automaton("X true").num_states == 1  # one letter: no second region exists
    a = automaton("X true", ["p"])
    assert not a.accepts(["p"]) and not a.accepts(["p", "p"]) and a.accepts(["p", ""])


def test_unsatisfiable_formula_has_only_the_initial_state():
    a = automaton("p1 & p2")
    assert a.num_states == 1 and a.accepting == frozenset() and a.transitions == []
    assert a.distance == [None]


@pytest.mark.parametrize("text", ["F (p1 & F (p2 & F p3))", "F p1 & F p2 & G !p4",
                                  "(p1 U p2) | X X p3", "F (p1 & X !p2) & F p3"])
def test_states_are_pairwise_distinguishable(text):
    a = automaton(text, ["p5"])
    for s, t in itertools.combinations(range(a.num_states), 2):
        assert distinguishable(a, s, t), (s, t)


def test_unknown_letter_and_non_nnf_input_are_errors():
    a = automaton("F p1")
    with pytest.raises(ValueError):
        a.step(a.initial, "p7")
    with pytest.raises(ValueError):
        build_automaton(ltl.parse("p1 -> F p2"))


def test_json_and_dot():
    a = automaton("F p1", ["p2"])
    data = a.to_json()
    assert data["states"] == 2 and data["initial"] == 0 and data["accepting"] == [1]
    assert [0, "p1", 1] in data["transitions"] and [0, "", 0] in data["transitions"]
    dot = a.to_dot()
    assert "1 [shape=doublecircle]" in dot and 'label="∅, p2"' in dot


def test_automaton_command(capsys):
    assert main(["automaton", "--formula", "F (p1 & F p2)", "--props", "p3,p4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["states"] == 3 and out["initial"] == 0 and out["accepting"] == [2]
    assert set(out["letters"]) == {"", "p1", "p2", "p3", "p4"}
    assert {letter for _, letter, _ in out["transitions"]} == {"", "p1", "p2", "p3", "p4"}
    assert main(["automaton", "--formula", "F p1", "--dot"]) == 0
    assert capsys.readouterr().out.startswith("digraph automaton {")


@pytest.mark.parametrize("argv, where", [
    (["--formula", "F p1 U"], "position 6"),
    (["--formula", "F p1", "--props", "p2,Bad"], "--props item 2"),
])
def test_automaton_command_bad_input(capsys, argv, where):
    assert main(["automaton", *argv, "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["error"]["where"] == where
