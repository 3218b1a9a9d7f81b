"""The deterministic automaton of a co-safe formula over the alphabet "in region p_i, or in none".

`build_automaton(ast, letters)` reads the formula's negation normal form (`kb.ltl.normalize`) and
builds, by formula progression, a DFA whose states are formulas: the obligation left for the rest
of the trace. Reading letter a in state f goes to prog(f, a), where prog(F g, a) =
prog(g, a) | F g, prog(g U h, a) = prog(h, a) | (prog(g, a) & g U h), prog(G g, a) =
prog(g, a) & G g, and prog(X g, a) = g, "and a next letter exists" when g alone would accept the
empty rest. The state reached by a trace accepts when the empty rest satisfies its formula (the
strong finite-trace semantics of ARCHITECTURE.md: X, F and U unfulfilled at the end are false,
G holds). A state's formula is kept in a minimal disjunctive normal form over the task's
temporal sub-formulas (and/or flattened, sorted as sets, deduplicated, true/false absorbed, and
x | (x & y) absorbed to x): without that last law `F a U F a` would progress into ever deeper
formulas; with it progression reaches finitely many states. The automaton is then
minimised by partition refinement (Moore) and the rejecting sink is dropped: a missing
transition means rejection.

Traces collapse consecutive repeats (X is "the next region entered"). For formulas without X the
language is stutter-invariant, so the minimal automaton already loops on a repeated letter; with
X, each state also remembers the last letter and a repeat of it leaves the state unchanged. The
planner can therefore step the automaton on every move, whether or not the region changed.

Why progression and not Spot or ltl2dfa: OMPL's Python wheel ships neither its LTL planner nor
an automaton construction, Spot has no PyPI wheel, and ltlf2dfa needs the external MONA tool and
is far slower on the planner's tasks than progression (bench/README.md, "Automaton
construction").
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from kb.errors import LimitExceeded
from kb.limits import MAX_AUTOMATON_CLAUSES, MAX_AUTOMATON_STATES, MAX_AUTOMATON_TRANSITIONS

TRUE, FALSE = 0, 1
#: A state's formula is a disjunction of clauses, each a conjunction of obligations (ids of
#: sub-formulas that are neither `and`, `or` nor a constant), kept minimal: no clause contains
#: another (absorption). Obligations are sub-formulas of the task, so the states are finite.
TRUE_DNF = frozenset({frozenset()})
FALSE_DNF = frozenset()


def _minimal(clauses) -> frozenset:
    """The clauses without those that contain another one (x | (x & y) = x)."""
    clauses = set(clauses)
    _check_clauses(len(clauses))
    if len(clauses) <= 1:
        return frozenset(clauses)
    kept: list[frozenset] = []
    for clause in sorted(clauses, key=len):
        if not any(k <= clause for k in kept):
            kept.append(clause)
    return frozenset(kept)


def _or(a: frozenset, b: frozenset) -> frozenset:
    return _minimal(a | b)


def _and(a: frozenset, b: frozenset) -> frozenset:
    if a == TRUE_DNF or not b:
        return b
    if b == TRUE_DNF or not a:
        return a
    if len(a) == 1 and len(b) == 1:  # one clause is minimal
        return frozenset({next(iter(a)) | next(iter(b))})
    _check_clauses(len(a) * len(b))
    return _minimal(x | y for x in a for y in b)


def _check_clauses(count: int) -> None:
    """Refuse a formula whose states need more than MAX_AUTOMATON_CLAUSES clauses (a
    conjunction of n disjunctions has 2^n), before they are built."""
    if count > MAX_AUTOMATON_CLAUSES:
        raise LimitExceeded(f"a state of this formula's automaton needs more than "
                            f"{MAX_AUTOMATON_CLAUSES} clauses", "formula", limit=MAX_AUTOMATON_CLAUSES)


class _Formulas:
    """Hash-consed sub-formulas (ints) of one task, with memoised progression of formulas in
    disjunctive normal form over them.

    Nodes: ("true",), ("false",), ("prop", p), ("nprop", p), ("and", f, g), ("or", f, g),
    ("next", f), ("eventually", f), ("always", f), ("until", f, g), ("release", f, g)."""

    def __init__(self):
        self.nodes: list[tuple] = [("true",), ("false",)]
        self.ids: dict[tuple, int] = {node: i for i, node in enumerate(self.nodes)}
        self._dnf: dict[int, frozenset] = {}
        self._progress_node: dict[tuple[int, str], frozenset] = {}
        self._progress: dict[tuple[frozenset, str], frozenset] = {}
        self.alive = self.make(("eventually", TRUE))  # "a next letter exists"

    def make(self, node: tuple) -> int:
        found = self.ids.get(node)
        if found is None:
            found = self.ids[node] = len(self.nodes)
            self.nodes.append(node)
        return found

    def from_ast(self, ast: tuple) -> int:
        op = ast[0]
        if op in ("true", "false"):
            return TRUE if op == "true" else FALSE
        if op == "prop":
            return self.make(("prop", ast[1]))
        if op == "not":
            if ast[1][0] != "prop":
                raise ValueError("build_automaton expects negation normal form (kb.ltl.normalize)")
            return self.make(("nprop", ast[1][1]))
        if op in ("next", "eventually", "always"):
            return self.make((op, self.from_ast(ast[1])))
        if op in ("and", "or", "until", "release"):
            return self.make((op, self.from_ast(ast[1]), self.from_ast(ast[2])))
        raise ValueError(f"build_automaton expects negation normal form, found {op!r}")

    def dnf(self, f: int) -> frozenset:
        """Sub-formula f as a minimal disjunction of clauses of obligations."""
        value = self._dnf.get(f)
        if value is None:
            node = self.nodes[f]
            if node[0] == "true":
                value = TRUE_DNF
            elif node[0] == "false":
                value = FALSE_DNF
            elif node[0] in ("and", "or"):
                combine = _and if node[0] == "and" else _or
                value = combine(self.dnf(node[1]), self.dnf(node[2]))
            else:
                value = frozenset({frozenset({f})})
            self._dnf[f] = value
        return value

    def end_clause(self, clause) -> bool:
        """Whether the empty rest of a trace meets every obligation of `clause`: only `always`
        and `release` hold there (X, F, U and atoms need a letter)."""
        return all(self.nodes[f][0] in ("always", "release") for f in clause)

    def end(self, dnf: frozenset) -> bool:
        return any(self.end_clause(clause) for clause in dnf)

    def progress(self, dnf: frozenset, letter: str) -> frozenset:
        """The formula left after reading `letter` in the formula `dnf`."""
        key = (dnf, letter)
        value = self._progress.get(key)
        if value is None:
            clauses = []
            for clause in dnf:
                single: set[int] = set()  # obligations progressing to one clause: just union
                several = []
                for f in clause:
                    progressed = self.progress_obligation(f, letter)
                    if not progressed:
                        break
                    if len(progressed) == 1:
                        single.update(next(iter(progressed)))
                    else:
                        several.append(progressed)
                else:
                    rest = frozenset({frozenset(single)})
                    for progressed in several:
                        rest = _and(rest, progressed)
                    clauses.extend(rest)
            value = self._progress[key] = _minimal(clauses)
        return value

    def progress_obligation(self, f: int, letter: str) -> frozenset:
        key = (f, letter)
        value = self._progress_node.get(key)
        if value is None:
            value = self._progress_node[key] = self._progress_one(f, self.nodes[f], letter)
        return value

    def _progress_one(self, f: int, node: tuple, letter: str) -> frozenset:
        op = node[0]
        if op == "prop":
            return TRUE_DNF if letter == node[1] else FALSE_DNF
        if op == "nprop":
            return FALSE_DNF if letter == node[1] else TRUE_DNF
        itself = frozenset({frozenset({f})})
        if op == "next":  # the rest must satisfy the operand, and must not be empty
            return _minimal(clause | {self.alive} if self.end_clause(clause) else clause
                            for clause in self.dnf(node[1]))
        now = self.progress(self.dnf(node[1]), letter)
        if op == "eventually":
            return _or(now, itself)
        if op == "always":
            return _and(now, itself)
        later = self.progress(self.dnf(node[2]), letter)
        if op == "until":
            return _or(later, _and(now, itself))
        if op == "release":
            return _and(later, _or(now, itself))
        raise AssertionError(op)


@dataclass
class Automaton:
    """A minimal DFA; states are 0..num_states-1, `initial` is 0 (the state before the first
    letter). `distance[s]` is the least number of letters from s to an accepting state (None
    only for the initial state of an unsatisfiable formula)."""

    initial: int
    accepting: frozenset
    letters: tuple
    num_states: int
    transitions: list  # (from, letter, to), sorted
    distance: list
    _rows: list = field(repr=False, default_factory=list)

    def step(self, state: int, letter: str) -> int | None:
        """The state after reading `letter` in `state`; None means the trace is rejected."""
        target = self._rows[state].get(letter)
        if target is None and letter not in self.letters:
            raise ValueError(f"{letter!r} is not a letter of this automaton: {self.letters}")
        return target

    def run(self, trace) -> int | None:
        """The state after reading every letter of `trace` from the initial state, or None."""
        state = self.initial
        for letter in trace:
            state = self.step(state, letter)
            if state is None:
                return None
        return state

    def accepts(self, trace) -> bool:
        return self.run(trace) in self.accepting

    def to_json(self) -> dict:
        """docs/CONTRACT.md section 3: states, initial, accepting, transitions; plus letters, distance."""
        return {"states": self.num_states, "initial": self.initial,
                "accepting": sorted(self.accepting),
                "transitions": [list(t) for t in self.transitions],
                "letters": list(self.letters), "distance": list(self.distance)}

    def to_dot(self) -> str:
        """Graphviz text: accepting states double-circled, letters of parallel edges merged,
        "" (in no region) written as ∅."""
        lines = ["digraph automaton {", "  rankdir=LR;", '  start [shape=point];']
        for s in range(self.num_states):
            shape = "doublecircle" if s in self.accepting else "circle"
            lines.append(f'  {s} [shape={shape}];')
        lines.append(f"  start -> {self.initial};")
        edges: dict[tuple[int, int], list[str]] = {}
        for source, letter, target in self.transitions:
            edges.setdefault((source, target), []).append(letter or "∅")
        for (source, target), labels in edges.items():
            lines.append(f'  {source} -> {target} [label="{", ".join(labels)}"];')
        lines.append("}")
        return "\n".join(lines) + "\n"


def _alphabet(ast, letters) -> tuple:
    from kb.ltl import propositions

    return tuple(sorted(set(letters) | propositions(ast) | {""}))


def _explore(formulas: _Formulas, root: frozenset, letters: tuple, remember_last: bool):
    """The complete DFA reachable from the initial state: (delta rows, accepting flags).
    State keys are (formula, last letter or None); key None is the initial state. A letter the
    formula does not mention progresses as "" does (every atom false), so it is progressed as "":
    a scene of a thousand regions does not cost a thousand progressions per state. Refuses a
    formula of more than MAX_AUTOMATON_STATES state formulas, or of more than
    MAX_AUTOMATON_TRANSITIONS transitions to explore, as soon as it finds one more."""
    mentioned = {node[1] for node in formulas.nodes if node[0] in ("prop", "nprop")}
    most_keys = MAX_AUTOMATON_TRANSITIONS // len(letters)
    state_formulas = set()
    keys: list = [None]
    index = {None: 0}
    rows: list[list[int]] = []
    queue = deque([None])
    while queue:
        key = queue.popleft()
        row = []
        for letter in letters:
            if key is not None and remember_last and key[1] == letter:
                row.append(index[key])
                continue
            f = formulas.progress(root if key is None else key[0],
                                  letter if letter in mentioned else "")
            target = (f, letter if remember_last and f else None)
            if target not in index:
                state_formulas.add(f)
                if len(state_formulas) > MAX_AUTOMATON_STATES:
                    raise LimitExceeded(f"this formula's automaton has more than "
                                        f"{MAX_AUTOMATON_STATES} states", "formula",
                                        limit=MAX_AUTOMATON_STATES)
                if len(keys) >= most_keys:
                    raise LimitExceeded(f"this formula's automaton over {len(letters)} letters "
                                        f"has more than {MAX_AUTOMATON_TRANSITIONS} transitions",
                                        "formula", limit=MAX_AUTOMATON_TRANSITIONS)
                index[target] = len(keys)
                keys.append(target)
                queue.append(target)
            row.append(index[target])
        rows.append(row)
    accepting = [key is not None and formulas.end(key[0]) for key in keys]
    return rows, accepting


def _minimise(rows: list[list[int]], accepting: list[bool]) -> list[int]:
    """Moore's partition refinement: the block of every state of the complete DFA."""
    block = [1 if a else 0 for a in accepting]
    count = len(set(block))
    while True:
        signatures: dict[tuple, int] = {}
        refined = [signatures.setdefault((block[s], *(block[t] for t in row)), len(signatures))
                   for s, row in enumerate(rows)]
        if len(signatures) == count:
            return refined
        block, count = refined, len(signatures)


def build_automaton(ast: tuple, letters=()) -> "Automaton":
    """The minimal DFA of the NNF formula `ast` over `letters` (region names; the formula's own
    propositions and "" are always added), numbered breadth-first from the initial state 0."""
    alphabet = _alphabet(ast, letters)
    formulas = _Formulas()
    root = formulas.dnf(formulas.from_ast(ast))
    remember_last = any(node[0] == "next" for node in formulas.nodes)
    rows, accepting = _explore(formulas, root, alphabet, remember_last)
    block = _minimise(rows, accepting)

    blocks = max(block) + 1
    block_rows = [None] * blocks
    block_accepting = [False] * blocks
    for s, row in enumerate(rows):
        block_rows[block[s]] = [block[t] for t in row]
        block_accepting[block[s]] = accepting[s]
    live = _reaching(block_rows, block_accepting)

    number = {block[0]: 0}
    order = [block[0]]
    for b in order:  # breadth-first over live blocks, letters in alphabet order
        for t in block_rows[b]:
            if t in live and t not in number:
                number[t] = len(order)
                order.append(t)
    transitions = [(number[b], letter, number[t])
                   for b in order for letter, t in zip(alphabet, block_rows[b]) if t in live]
    state_rows = [dict() for _ in order]
    for source, letter, target in transitions:
        state_rows[source][letter] = target
    accepting_states = frozenset(number[b] for b in order if block_accepting[b])
    return Automaton(initial=0, accepting=accepting_states, letters=alphabet,
                     num_states=len(order), transitions=transitions,
                     distance=_distances(len(order), transitions, accepting_states),
                     _rows=state_rows)


def _reaching(rows: list[list[int]], accepting: list[bool]) -> set[int]:
    """The states from which an accepting state is reachable."""
    incoming: dict[int, set[int]] = {}
    for s, row in enumerate(rows):
        for t in row:
            incoming.setdefault(t, set()).add(s)
    live = {s for s, a in enumerate(accepting) if a}
    frontier = list(live)
    while frontier:
        t = frontier.pop()
        for s in incoming.get(t, ()):
            if s not in live:
                live.add(s)
                frontier.append(s)
    return live


def _distances(n: int, transitions, accepting) -> list:
    """Breadth-first distance to acceptance over reversed transitions."""
    incoming: list[list[int]] = [[] for _ in range(n)]
    for source, _, target in transitions:
        incoming[target].append(source)
    distance: list = [None] * n
    queue = deque(sorted(accepting))
    for s in queue:
        distance[s] = 0
    while queue:
        t = queue.popleft()
        for s in incoming[t]:
            if distance[s] is None:
                distance[s] = distance[t] + 1
                queue.append(s)
    return distance
