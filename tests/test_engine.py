"""The Prolog engine bridge: terms in and out, errors, threads; no goal is ever parsed from text."""

import threading

import pytest

from kb import prolog_bridge
from kb.engine import Compound, PString, PrologError, Var, deadline, get_engine
from kb.errors import ReasoningTimeout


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


def test_calls_from_threads_inside_prolog_at_once(engine):
    """Four threads inside one goal each at the same time, each on its own Prolog engine: every
    goal says it arrived and then waits for its go, which is sent only once all four have
    arrived (a barrier in Prolog's message queues), and each answer is its own thread's."""
    for queue in ("engine_test_arrivals", "engine_test_go"):
        engine.once("system", "message_queue_create", Var(), [Compound("alias", queue)])
    results = {}

    def work(i):
        goal = Compound(",", Compound("thread_send_message", "engine_test_arrivals", Compound("arrived", i)),
                        Compound(",", Compound("thread_get_message", "engine_test_go", Compound("go", i),
                                               [Compound("timeout", 60)]),
                                 Compound("append", [i], [i], Var())))
        results[i] = engine.once("system", "call", goal)

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(4)]
    try:
        for t in threads:
            t.start()
        arrived = [engine.once("system", "thread_get_message", "engine_test_arrivals",
                               Compound("arrived", Var()), [Compound("timeout", 60)]) for _ in threads]
        assert None not in arrived  # all four are inside Prolog, waiting for their go
        assert sorted(a[0] for a in arrived) == [0, 1, 2, 3] and not results
        for i in range(4):
            engine.once("system", "thread_send_message", "engine_test_go", Compound("go", i))
        for t in threads:
            t.join(60)
        assert results == {i: ([i, i],) for i in range(4)}
    finally:
        for queue in ("engine_test_arrivals", "engine_test_go"):
            engine.once("system", "message_queue_destroy", queue)


def test_unicode_text_crosses_intact(engine):
    for text in ("é", "□ ♦ ∧", "p₁"):
        assert engine.once("system", "atom_length", text, Var()) == (len(text),)
        assert engine.once("system", "string_length", PString(text), Var()) == (len(text),)
        (codes,) = engine.once("system", "atom_codes", Var(), [ord(c) for c in text])
        assert codes == text
        (s,) = engine.once("system", "string_codes", Var(), [ord(c) for c in text])
        assert s == text and isinstance(s, PString)


FOREVER = Compound("forall", Compound("between", 1, "inf", Var()), "true")


def test_a_goal_past_its_deadline_is_stopped_and_the_thread_goes_on(engine):
    with deadline(0.2):
        with pytest.raises(ReasoningTimeout) as stopped:
            engine.once("system", "call", FOREVER)
        with pytest.raises(ReasoningTimeout):  # the deadline has passed: no goal starts
            engine.once("lists", "append", [1], [2], Var())
    assert "0.2 s" in str(stopped.value)
    assert engine.once("lists", "append", [1], [2], Var()) == ([1, 2],)


def test_a_deadline_keeps_every_solution_and_its_variables(engine):
    plain = engine.all("lists", "append", Var(), Var(), [1, 2, 3])
    with deadline(10):
        assert engine.all("lists", "append", Var(), Var(), [1, 2, 3]) == plain
        assert engine.all("lists", "member", Var(), [1, 2, 3], limit=2) == [(1,), (2,)]
        shared = Var()  # one Var twice is one variable, also inside lists
        assert engine.once("system", "=", [shared, 2], [1, shared]) is None
        assert engine.once("system", "=", [shared, Var()], [1, 1]) == (1, 1)


def test_threads_run_goals_side_by_side(engine):
    """A goal running in one thread does not hold up the others: they finish theirs while it
    waits inside Prolog (each thread runs on a Prolog engine of its own), until it is told to
    stop."""
    blocked, done, finished = threading.Event(), threading.Event(), []
    engine.once("system", "message_queue_create", Var(), [Compound("alias", "engine_test_stop")])

    def wait_for_stop():
        blocked.set()
        engine.once("system", "thread_get_message", "engine_test_stop", "stop")
        done.set()

    def work(i):
        finished.append(engine.once("lists", "append", [i], [i], Var())[0])

    waiter = threading.Thread(target=wait_for_stop, daemon=True)
    waiter.start()
    assert blocked.wait(60)
    for _ in range(1200):  # until the waiter waits inside Prolog
        if engine.once("system", "message_queue_property", "engine_test_stop", Compound("waiting", 1)) is not None:
            break
        threading.Event().wait(0.05)
    workers = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(8)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(60)
    assert sorted(finished) == [[i, i] for i in range(8)] and not done.is_set()
    engine.once("system", "thread_send_message", "engine_test_stop", "stop")
    waiter.join(60)
    assert done.is_set()
    engine.once("system", "message_queue_destroy", "engine_test_stop")


def test_atoms_kept_by_a_thread_are_bounded_and_answers_stay_right(engine, monkeypatch):
    monkeypatch.setattr(prolog_bridge, "ATOMS_KEPT", 50)

    def names(n):
        bridge = prolog_bridge.bridge()
        for i in range(n):
            name = f"client-name-{i}-é"
            assert engine.once("system", "atom_length", name, Var()) == (len(name),)
            assert engine.once("system", "atom_concat", name, "x", Var()) == (name + "x",)
        return len(bridge.atoms), len(bridge.names)

    kept = []
    t = threading.Thread(target=lambda: kept.append(names(400)))
    t.start()
    t.join()
    assert kept and max(kept[0]) <= 50


def resident_mb() -> float:
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


def test_reading_strings_keeps_no_buffers(engine):
    """Each string read from Prolog was converted in a buffer SWI-Prolog never freed for an
    embedding program (three times the string's size): 2000 answers of 20 KB would keep 120 MB."""
    text = PString("é" * 20_000)
    for _ in range(100):
        engine.once("system", "string_concat", text, PString(""), Var())
    before = resident_mb()
    for _ in range(2000):
        (same,) = engine.once("system", "string_concat", text, PString(""), Var())
    assert same == text and resident_mb() - before < 40
