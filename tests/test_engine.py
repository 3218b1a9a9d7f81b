"""The Prolog engine bridge: terms in and out, errors, threads; no goal is ever parsed from text."""

import threading

import pytest

from kb.engine import Compound, PString, PrologError, Var, get_engine


@pytest.fixture(scope="module")
def engine():
    return get_engine()


def test_values_round_trip(engine):
    value = [1, -2, 2.5, "atom with spaces", PString("a string"), Compound("f", "x", [1.0, Compound("g")]), []]
    (out,) = engine.once("system", "=", value, Var())
    assert out == [1, -2, 2.5, "atom with spaces", "a string", Compound("f", "x", [1.0, "g"]), []]
    assert isinstance(out[4], PString) and not isinstance(out[3], PString)


def test_failure_and_all_solutions(engine):
    assert engine.once("lists", "member", 3, [1, 2]) is None
    assert engine.all("lists", "append", Var(), Var(), [1, 2]) == [([], [1, 2]), ([1], [2]), ([1, 2], [])]
    assert len(engine.all("lists", "member", Var(), [1, 2, 3], limit=2)) == 2


def test_prolog_exceptions_are_raised(engine):
    with pytest.raises(PrologError) as err:
        engine.once("system", "atom_length", Var(), Var())
    assert err.value.term.name == "error"


def test_text_that_looks_like_code_stays_data(engine):
    evil = "p1), halt, (true"
    (out,) = engine.once("system", "atom_length", evil, Var())
    assert out == len(evil)
    (same,) = engine.once("system", "=", Compound("prop", evil), Var())
    assert same == Compound("prop", evil)


def test_calls_from_other_threads(engine):
    results = []

    def work(i):
        results.append(engine.once("lists", "append", [i], [i], Var())[0])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(results) == [[i, i] for i in range(4)]


def test_unicode_text_crosses_intact(engine):
    for text in ("é", "□ ♦ ∧", "p₁"):
        assert engine.once("system", "atom_length", text, Var()) == (len(text),)
        assert engine.once("system", "string_length", PString(text), Var()) == (len(text),)
        (codes,) = engine.once("system", "atom_codes", Var(), [ord(c) for c in text])
        assert codes == text
        (s,) = engine.once("system", "string_codes", Var(), [ord(c) for c in text])
        assert s == text and isinstance(s, PString)
