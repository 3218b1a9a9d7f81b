"""LTL formulas: the parser (spellings, precedence, errors), the printer, terms, and the Prolog
module's NNF, co-safety refusals, the paper's simplification and trace satisfaction (its plunit
suite, prolog_rules/ltl.plt, runs from tests/test_prolog.py)."""

import json

import pytest

from kb import ltl
from kb.engine import Compound
from kb.errors import FormulaError
from ontoplan.cli import main

P, Q = ("prop", "p"), ("prop", "q")


@pytest.mark.parametrize("text, expected", [
    ("!p", ("not", P)), ("not p", ("not", P)), ("¬p", ("not", P)),
    ("p & q", ("and", P, Q)), ("p && q", ("and", P, Q)), ("p and q", ("and", P, Q)),
    ("p ∧ q", ("and", P, Q)),
    ("p | q", ("or", P, Q)), ("p || q", ("or", P, Q)), ("p or q", ("or", P, Q)),
    ("p ∨ q", ("or", P, Q)),
    ("p -> q", ("implies", P, Q)), ("p => q", ("implies", P, Q)), ("p ⇒ q", ("implies", P, Q)),
    ("p <-> q", ("iff", P, Q)), ("p <=> q", ("iff", P, Q)), ("p ⇔ q", ("iff", P, Q)),
    ("X p", ("next", P)), ("○p", ("next", P)), ("◯ p", ("next", P)),
    ("F p", ("eventually", P)), ("<> p", ("eventually", P)), ("♦p", ("eventually", P)),
    ("◇p", ("eventually", P)),
    ("G p", ("always", P)), ("[] p", ("always", P)), ("□p", ("always", P)),
    ("p U q", ("until", P, Q)), ("p R q", ("release", P, Q)),
    ("true", ("true",)), ("1", ("true",)), ("⊤", ("true",)),
    ("false", ("false",)), ("0", ("false",)), ("⊥", ("false",)),
    ("Fp", ("eventually", P)), ("GFp", ("always", ("eventually", P))),
])
def test_every_operator_spelling(text, expected):
    assert ltl.parse(text) == expected


@pytest.mark.parametrize("text, same_as", [
    ("F p U q", "(F p) U q"),                      # unary binds tighter than U
    ("p U q & q", "(p U q) & q"),                  # U tighter than &
    ("p & q | q", "(p & q) | q"),                  # & tighter than |
    ("p | q -> q", "(p | q) -> q"),                # | tighter than ->
    ("p -> q <-> q", "(p -> q) <-> q"),            # -> tighter than <->
    ("p U q U p", "p U (q U p)"),                  # U right-assoc
    ("p R q R p", "p R (q R p)"),
    ("p -> q -> p", "p -> (q -> p)"),              # -> right-assoc
    ("p & q & p", "(p & q) & p"),
    ("p <-> q <-> p", "(p <-> q) <-> p"),
    ("!p U q", "(!p) U q"),
    ("X !F p", "X (!(F p))"),
])
def test_precedence_and_associativity(text, same_as):
    assert ltl.parse(text) == ltl.parse(same_as)


def test_paper_unicode_formula():
    assert ltl.parse("♦(π1 ∧ ♦(π2 ∧ ♦(π3 ∨ π4)))".replace("π", "p")) == \
        ltl.parse("F (p1 & F (p2 & F (p3 | p4)))")
    assert ltl.parse("□¬p3 ∧ ◇p1") == ("and", ("always", ("not", ("prop", "p3"))),
                                        ("eventually", ("prop", "p1")))


@pytest.mark.parametrize("text, position, message", [
    ("F (p1 & )", 8, "expected a proposition or '(' at position 8, found ')'"),
    ("p1 &", 4, "expected a proposition or '(' at position 4, found end of formula"),
    ("(p1 | p2", 8, "expected ')' at position 8, found end of formula"),
    ("p1 p2", 3, "expected an operator or the end of the formula at position 3, found 'p2'"),
    ("", 0, "expected a formula at position 0"),
    ("p1 # p2", 3, "unexpected character '#' at position 3"),
    ("F Room1", 2, "unknown word 'Room1' at position 2"),
    ("p1 W p2", 3, "operator 'W' (weak until) at position 3 is not supported"),
    ("p ^ q", 2, "operator '^' (exclusive or) at position 2 is not supported"),
    ("◇(p ∧ )", 6, "expected a proposition or '(' at position 6, found ')'"),
])
def test_parse_errors_name_position_and_expectation(text, position, message):
    with pytest.raises(FormulaError) as err:
        ltl.parse(text)
    assert err.value.position == position
    assert message in str(err.value)
    assert err.value.formula == text
    assert err.value.exit_code == 3


@pytest.mark.parametrize("text, position", [
    ("F and", 2), ("F or", 2), ("F implies", 2), ("F iff", 2), ("F xor", 2), ("F not", 5),
])
def test_keyword_named_propositions_are_refused(text, position):
    with pytest.raises(FormulaError) as err:
        ltl.parse(text)
    assert err.value.position == position
    keyword = text.split()[1]
    assert not ltl.is_proposition(keyword)


def test_constant_words_are_constants_not_propositions():
    assert ltl.propositions(ltl.parse("true U (false | p1)")) == {"p1"}


@pytest.mark.parametrize("text", [
    "F p1", "!p3", "G !p3", "p1 U p2", "F (p1 & F (p2 & F p4))", "F p1 | (F p2 & F p3)",
    "F p1 & F p2 & F p3", "p1 | p2 | p3", "a U b U c", "(a U b) U c", "a -> b -> c",
    "(a -> b) -> c", "!(a & b)", "X X a", "F !a", "(a <-> b) R c", "true & !false",
])
def test_printer_is_canonical_and_reads_back(text):
    ast = ltl.parse(text)
    assert ltl.to_text(ast) == text
    assert ltl.parse(ltl.to_text(ast)) == ast


def test_printer_normalises_spellings_and_parentheses():
    assert ltl.to_text(ltl.parse("♦(π1∧♦π2)".replace("π", "p"))) == "F (p1 & F p2)"
    assert ltl.to_text(ltl.parse("((p1)) || p2 and p3")) == "p1 | (p2 & p3)"
    assert ltl.to_text(ltl.parse("[]!p3 && <>p1")) == "G !p3 & F p1"


def test_terms_round_trip():
    ast = ltl.parse("F (p1 & X (p2 U !p3)) & G (true -> !p4)")
    term = ltl.to_term(ast)
    assert term.args[0] == Compound("eventually", Compound("and", Compound("prop", "p1"),
        Compound("next", Compound("until", Compound("prop", "p2"),
                                  Compound("not", Compound("prop", "p3"))))))
    assert ltl.from_term(term) == ast
    assert ltl.propositions(ast) == {"p1", "p2", "p3", "p4"}
    with pytest.raises(ValueError):
        ltl.from_term(Compound("eventually", "p1", "p2"))


@pytest.mark.parametrize("text, nnf", [
    ("!F p1", "G !p1"),
    ("F p1 & !(p2 | X p3)", "F p1 & !p2 & X !p3"),
    ("p1 -> F p2", "!p1 | F p2"),
    ("!(p1 -> F p2)", "p1 & G !p2"),
    ("!!F p1", "F p1"),
    ("!true | false", "false | false"),
])
def test_normalize_gives_negation_normal_form(text, nnf):
    assert ltl.to_text(ltl.normalize(text)) == nnf


@pytest.mark.parametrize("text, position, operator, why", [
    ("F p1 | G !p3", 7, "'G'", "only as a top-level conjunct"),
    ("G F p1", 0, "'G'", "must be propositional"),
    ("!(p1 U p2)", 5, "'U' at position 5, which is release (R)", "no release"),
    ("p1 R p2", 3, "'R'", "no release"),
    ("F (p1 & !F p2)", 9, "'F' at position 9, which is always (G)", "only as a top-level"),
    ("□◇p1", 0, "'G'", "must be propositional"),
])
def test_cosafety_refusals_name_operator_and_position(text, position, operator, why):
    with pytest.raises(FormulaError) as err:
        ltl.normalize(text)
    assert err.value.position == position
    assert f"{operator}" in str(err.value) and f"at position {position}" in str(err.value)
    assert why in str(err.value)


def test_safety_conjuncts_are_accepted():
    nnf = ltl.normalize("F (p1 & F p2) & G !p3 & !F p4")
    assert ltl.to_text(nnf) == "F (p1 & F p2) & G !p3 & G !p4"


def test_unknown_proposition_is_refused_with_position():
    with pytest.raises(FormulaError) as err:
        ltl.normalize("F p1 & F p9", known_props=["p1", "p2"])
    assert err.value.position == 9
    assert "unknown proposition 'p9'" in str(err.value)


@pytest.mark.parametrize("text, nonvalid, expected", [
    ("F p1 | (F p2 & F p3)", ["p3"], "F p1"),                                # the paper's examples
    ("F (p1 & F (p2 & F (p3 | p4)))", ["p3"], "F (p1 & F (p2 & F p4))"),
    ("F p3 & F p1", ["p3"], None),
    ("F p1 & G !p3", ["p3"], "F p1"),                                        # negated: true
    ("p3 U p1", ["p3"], "p1"),                                               # until's left: a disjunct
    ("F (p1 & F (p2 & F (p3 | p4)))", ["p3", "p4"], None),
    ("F p1 | F p2", [], "F p1 | F p2"),
    ("F (p1 | p3) & F (p2 | p4)", ["p4", "p3"], "F p1 & F p2"),
])
def test_simplify_as_the_contract_states(text, nonvalid, expected):
    psi = ltl.simplify(ltl.normalize(text), nonvalid)
    assert (None if psi is None else ltl.to_text(psi)) == expected


@pytest.mark.parametrize("text, trace, satisfied", [
    ("F (p1 & F p2)", ["", "p1", "", "p2"], True),
    ("F (p1 & F p2)", ["p2", "p1"], False),
    ("p1 & X p2", ["p1", "p1", "p2"], True),                 # repeats collapse: X = next region
    ("p1 & X p2", ["p1", "", "p2"], False),
    ("X true", ["p1", "p1"], False),                          # X needs a next letter
    ("F p1 & G !p3", ["", "p1", ""], True),
    ("F p1 & G !p3", ["", "p1", "p3"], False),                # G holds at every letter
    ("!p3", ["", "p3"], True),                                # !p3 constrains the first instant
    ("p1 U p2", ["p1", "p2"], True),
    ("p1 U p2", ["p1", ""], False),
    ("F p1 | (F p2 & F p3)", ["p3", "", "p2"], True),
])
def test_satisfies(text, trace, satisfied):
    assert ltl.satisfies(trace, ltl.normalize(text)) is satisfied


def test_check_trace_command(capsys):
    assert main(["check-trace", "--formula", "F (p1 & F p2)", "--trace", ",p1,,p2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {
        "satisfied": True, "formula": "F (p1 & F p2)", "trace": ["", "p1", "", "p2"]}
    assert main(["check-trace", "--formula", "p1 & X p2", "--trace", "p1,p1,", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["satisfied"] is False


@pytest.mark.parametrize("argv, where", [
    (["--formula", "F (p1 &", "--trace", "p1"], "position 7"),
    (["--formula", "G F p1", "--trace", "p1"], "position 0"),
    (["--formula", "F p1", "--trace", "p1,Room 2"], "--trace item 2"),
])
def test_check_trace_bad_input_exits_3(capsys, argv, where):
    assert main(["check-trace", *argv, "--json"]) == 3
    captured = capsys.readouterr()
    assert json.loads(captured.out)["error"]["where"] == where
    assert where in captured.err
