"""Property tests: the automaton against Prolog's direct evaluation, the paper's simplification
against the original formula on traces avoiding the nonvalid regions, and printer round trips."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kb import ltl
from planner_backend.search.automaton import build_automaton

PROPS = ["a", "b", "c"]
LETTERS = ["", *PROPS, "d"]  # "d": a region the formulas never mention
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

atoms = st.one_of(st.sampled_from(PROPS).map(lambda p: ("prop", p)),
                  st.sampled_from(PROPS).map(lambda p: ("not", ("prop", p))),
                  st.sampled_from([("true",), ("false",)]))
propositional = st.recursive(
    atoms, lambda sub: st.tuples(st.sampled_from(["and", "or"]), sub, sub), max_leaves=4)


def _temporal(operators, binary):
    def extend(sub):
        return st.one_of(st.tuples(st.sampled_from(operators), sub),
                         st.tuples(st.sampled_from(binary), sub, sub))
    return extend


#: Any formula in negation normal form (also outside the supported fragment).
nnf_formulas = st.recursive(
    atoms, _temporal(["next", "eventually", "always"], ["and", "or", "until", "release"]),
    max_leaves=6)
#: Supported formulas: a syntactically co-safe part, optionally with a safety conjunct G ψ.
cosafe_part = st.recursive(
    atoms, _temporal(["next", "eventually"], ["and", "or", "until"]), max_leaves=6)
supported = st.one_of(
    cosafe_part,
    st.tuples(cosafe_part, propositional).map(lambda fg: ("and", fg[0], ("always", fg[1]))))
words = st.lists(st.sampled_from(LETTERS), max_size=7)


@SETTINGS
@given(nnf_formulas, st.lists(words, min_size=1, max_size=12))
def test_automaton_accepts_exactly_what_prolog_satisfies(formula, traces):
    automaton = build_automaton(formula, LETTERS)
    for trace in traces:
        assert automaton.accepts(trace) == ltl.satisfies(trace, formula), (ltl.to_text(formula), trace)


@SETTINGS
@given(supported, st.sets(st.sampled_from(PROPS), min_size=1), st.data())
def test_simplified_formula_agrees_on_traces_avoiding_nonvalid_regions(formula, nonvalid, data):
    assert ltl.normalize(ltl.to_text(formula)) is not None  # the generator stays supported
    psi = ltl.simplify(formula, nonvalid)
    avoiding = [letter for letter in LETTERS if letter not in nonvalid]
    traces = data.draw(st.lists(st.lists(st.sampled_from(avoiding), min_size=1, max_size=7),
                                min_size=1, max_size=10))
    for trace in traces:
        expected = ltl.satisfies(trace, formula)
        if psi is None:
            assert not expected, (ltl.to_text(formula), nonvalid, trace)
        else:
            assert ltl.satisfies(trace, psi) == expected, (ltl.to_text(formula), ltl.to_text(psi),
                                                          trace)


any_formula = st.recursive(
    st.one_of(st.sampled_from(PROPS + ["p_1", "room2"]).map(lambda p: ("prop", p)),
              st.sampled_from([("true",), ("false",)])),
    lambda sub: st.one_of(
        st.tuples(st.sampled_from(["not", "next", "eventually", "always"]), sub),
        st.tuples(st.sampled_from(["and", "or", "implies", "iff", "until", "release"]), sub, sub)),
    max_leaves=8)


def left_associated(ast):
    """`ast` with chains of `and`/`or` regrouped to the left, as the parser reads them."""
    if ast[0] in ("and", "or"):
        chain = []

        def collect(node):
            if node[0] == ast[0]:
                collect(node[1])
                collect(node[2])
            else:
                chain.append(left_associated(node))
        collect(ast)
        result = chain[0]
        for operand in chain[1:]:
            result = (ast[0], result, operand)
        return result
    if ast[0] in ltl.UNARY or ast[0] in ltl.BINARY:
        return (ast[0], *(left_associated(child) for child in ast[1:]))
    return ast


@settings(max_examples=400, deadline=None)
@given(any_formula)
def test_parser_reads_back_what_the_printer_writes(formula):
    text = ltl.to_text(formula)
    assert ltl.parse(text) == left_associated(formula), text
    assert ltl.to_text(ltl.parse(text)) == text
