"""LTL formulas (docs/CONTRACT.md, section 2): the parser, the canonical printer, AST <-> Prolog terms.

The AST is nested tuples (ARCHITECTURE.md "LTL formulas"): `("prop", "p1")`, `("true",)`,
`("false",)`, `("not", f)`, `("and", a, b)`, `("or", a, b)`, `("implies", a, b)`, `("iff", a, b)`,
`("next", f)`, `("eventually", f)`, `("always", f)`, `("until", a, b)`, `("release", a, b)`.
A node's children sit at tuple indices 1 and 2, which are also their Prolog argument numbers, so a
path of argument numbers names the same sub-formula in the AST and in the term.

The syntax is Spot's (as `ltl2tgba` reads it) for the contract's operators, plus the words
`not and or` and the paper's Unicode symbols. Precedence, tightest first: unary operators,
`U`/`R` (right-assoc), `&`, `|`, `->` (right-assoc), `<->` (left-assoc). Like Spot, a word made
of unary operator letters and a proposition (`GFp1`) reads as the operators applied to it.

The reasoning on formulas (negation normal form, co-safety, simplification, trace satisfaction)
lives in the Prolog module `prolog_rules/ltl.pl`; `normalize` calls it. SWI-Prolog is loaded when
a formula is first reasoned about, not when this module is imported: a planner that asks a
knowledge service for its normal forms (`KnowledgeBase.normal_form`) parses and prints formulas
without it.
"""

from __future__ import annotations

import re
from functools import lru_cache

from kb.terms import Compound, Var
from kb.errors import BadInput, FormulaError, LimitExceeded
from kb.limits import (MAX_FORMULA_DEPTH, MAX_FORMULA_LENGTH, MAX_NORMAL_FORM_SIZE, MAX_REGIONS,
                       check_length, shown)
from kb.scene import LTL_KEYWORDS, PROPOSITION_RE

UNARY = ("not", "next", "eventually", "always")
BINARY = ("and", "or", "implies", "iff", "until", "release")
CONSTANTS = ("true", "false")

#: Spellings of every token: symbol or word -> the AST operator (or constant, or a parenthesis).
_SPELLINGS = {
    "!": "not", "not": "not", "¬": "not",
    "&": "and", "&&": "and", "and": "and", "∧": "and",
    "|": "or", "||": "or", "or": "or", "∨": "or",
    "->": "implies", "=>": "implies", "⇒": "implies",
    "<->": "iff", "<=>": "iff", "⇔": "iff",
    "X": "next", "○": "next", "◯": "next",
    "F": "eventually", "<>": "eventually", "♦": "eventually", "◇": "eventually",
    "G": "always", "[]": "always", "□": "always",
    "U": "until", "R": "release",
    "true": "true", "1": "true", "⊤": "true",
    "false": "false", "0": "false", "⊥": "false",
    "(": "(", ")": ")",
}
#: Spot operators outside the contract, named in the error instead of "unknown word".
_UNSUPPORTED = {"W": "weak until", "M": "strong release", "xor": "exclusive or", "^": "exclusive or"}
_SYMBOLS = sorted((s for s in _SPELLINGS if not s.isalnum()), key=len, reverse=True)
_WORD_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|[0-9]+")
_UNARY_LETTERS = "XFG"

#: Binding strength of the binary operators (higher binds tighter) and their associativity.
_BINARY_PRECEDENCE = {"iff": 1, "implies": 2, "or": 3, "and": 4, "until": 5, "release": 5}
_RIGHT_ASSOCIATIVE = {"implies", "until", "release"}
_ASCII = {"not": "!", "and": "&", "or": "|", "implies": "->", "iff": "<->", "next": "X",
          "eventually": "F", "always": "G", "until": "U", "release": "R"}


def is_proposition(word: str) -> bool:
    """Whether `word` can name a proposition (a region): `[a-z_][a-z0-9_]*`, not a keyword."""
    return bool(PROPOSITION_RE.fullmatch(word)) and word not in LTL_KEYWORDS


def region_letters(text: str, option: str, *, none_allowed: bool) -> list[str]:
    """The comma-separated region names of a command-line option (`--props`, `--trace`), each
    checked to be a proposition; with `none_allowed`, an empty item is the letter "" (no region),
    otherwise empty items are dropped. BadInput names the option and the item."""
    items = [item.strip() for item in text.split(",")]
    letters = items if none_allowed else [item for item in items if item]
    if not none_allowed:
        check_length(letters, MAX_REGIONS, option, "region names")
    for i, letter in enumerate(letters):
        if (letter or not none_allowed) and not is_proposition(letter):
            raise BadInput(f"{shown(letter)} is not a region name ([a-z_][a-z0-9_]*, not a keyword)"
                           + (" nor empty" if none_allowed else ""), f"{option} item {i + 1}")
    return letters


# --- lexer -----------------------------------------------------------------------------------


def _describe(token) -> str:
    return "end of formula" if token is None else repr(token[2])


def _tokens(text: str):
    """The tokens of `text` as (kind, offset, spelling): kind is an AST operator, a constant,
    a parenthesis or "prop"."""
    tokens = []
    i = 0
    while i < len(text):
        ch = text[i]
        if ch.isspace():
            i += 1
            continue
        word = _WORD_RE.match(text, i)
        if word:
            tokens.extend(_word_tokens(word.group(), i, text))
            i = word.end()
            continue
        symbol = next((s for s in _SYMBOLS if text.startswith(s, i)), None)
        if symbol is None:
            if ch in _UNSUPPORTED:
                raise FormulaError(f"operator {ch!r} ({_UNSUPPORTED[ch]}) at position {i} is not "
                                   "supported", i, text)
            raise FormulaError(f"unexpected character {ch!r} at position {i}", i, text)
        tokens.append((_SPELLINGS[symbol], i, symbol))
        i += len(symbol)
    return tokens


def _word_tokens(word: str, offset: int, text: str):
    if word in _SPELLINGS:
        return [(_SPELLINGS[word], offset, word)]
    if is_proposition(word):
        return [("prop", offset, word)]
    if word in _UNSUPPORTED:
        raise FormulaError(f"operator {word!r} ({_UNSUPPORTED[word]}) at position {offset} is not "
                           "supported", offset, text)
    if PROPOSITION_RE.fullmatch(word):  # a keyword that is not an operator of the contract
        raise FormulaError(f"{word!r} at position {offset} is a keyword, not a proposition",
                           offset, text)
    letters = len(word) - len(word.lstrip(_UNARY_LETTERS))
    rest = word[letters:]
    if letters and (not rest or is_proposition(rest)):  # Spot's `GFp1`
        ops = [(_SPELLINGS[c], offset + k, c) for k, c in enumerate(word[:letters])]
        return ops + ([("prop", offset + letters, rest)] if rest else [])
    raise FormulaError(f"unknown word {word!r} at position {offset} (propositions are "
                       "lower-case: [a-z_][a-z0-9_]*)", offset, text)


# --- parser ----------------------------------------------------------------------------------


class _Parser:
    """Precedence climbing over the token list; records each node's offset by its path.

    Chains of a left-associative operator (`p1 | p2 | ...`) are read in a loop; parentheses,
    unary operators and right-associative operands recurse, one level each. Both the recursion
    and the depth of the tree built are held to MAX_FORMULA_DEPTH, so that neither this parser
    nor any recursive walk of the tree after it (the printer, the terms, the automaton) can go
    deeper than that."""

    def __init__(self, text: str):
        self.text = text
        self.tokens = _tokens(text)
        self.index = 0
        self.offsets: dict[int, int] = {}  # id(node) -> offset; turned into paths at the end
        self.depths: dict[int, int] = {}  # id(node) -> levels of operators down to its leaves

    def peek(self):
        return self.tokens[self.index] if self.index < len(self.tokens) else None

    def fail(self, expected: str):
        token = self.peek()
        position = len(self.text) if token is None else token[1]
        raise FormulaError(f"expected {expected} at position {position}, found {_describe(token)}",
                           position, self.text)

    def too_deep(self, offset: int):
        raise LimitExceeded(f"the formula nests deeper than {MAX_FORMULA_DEPTH} levels at "
                            f"position {offset} (every operator is a level, also each of a chain "
                            "such as `p1 | p2 | p3`)", position=offset, limit=MAX_FORMULA_DEPTH)

    def node(self, offset, *parts):
        n = tuple(parts)
        depth = 1 + max((self.depths[id(child)] for child in parts[1:] if isinstance(child, tuple)),
                        default=0)
        if depth > MAX_FORMULA_DEPTH:
            self.too_deep(offset)
        self.offsets.setdefault(id(n), offset)
        self.depths.setdefault(id(n), depth)
        return n

    def formula(self, min_precedence=1, level=0):
        left = self.unary(level)
        while True:
            token = self.peek()
            op = token and token[0]
            precedence = _BINARY_PRECEDENCE.get(op)
            if precedence is None or precedence < min_precedence:
                return left
            self.index += 1
            right = self.formula(precedence if op in _RIGHT_ASSOCIATIVE else precedence + 1,
                                 level + 1)
            left = self.node(token[1], op, left, right)

    def unary(self, level):
        token = self.peek()
        if token is None:
            self.fail("a proposition or '('")
        kind, offset, _ = token
        if level > MAX_FORMULA_DEPTH:
            self.too_deep(offset)
        if kind in UNARY:
            self.index += 1
            return self.node(offset, kind, self.unary(level + 1))
        if kind in CONSTANTS:
            self.index += 1
            return self.node(offset, kind)
        if kind == "prop":
            self.index += 1
            return self.node(offset, "prop", token[2])
        if kind == "(":
            self.index += 1
            inner = self.formula(1, level + 1)
            if self.peek() is None or self.peek()[0] != ")":
                self.fail("')'")
            self.index += 1
            return inner
        self.fail("a proposition or '('")

    def parse(self):
        if not self.tokens:
            self.fail("a formula")
        ast = self.formula()
        if self.peek() is not None:
            self.fail("an operator or the end of the formula")
        positions = {path: self.offsets[id(node)] for path, node in _nodes(ast)}
        _normal_form_size(ast, (), positions)
        return ast, positions


def _normal_form_size(ast, path, positions) -> int:
    """A bound on the operators and propositions of the negation normal form of `ast` (a
    proposition counted with the negation it may take), each sub-formula visited once; past
    MAX_NORMAL_FORM_SIZE, LimitExceeded at the innermost operator that goes beyond it. The
    recursion is as deep as the tree, which the parser held to MAX_FORMULA_DEPTH."""
    op = ast[0]
    if op == "prop":
        return 2
    if op in CONSTANTS:
        return 1
    sizes = [_normal_form_size(child, path + (i,), positions) for i, child in enumerate(ast[1:], start=1)]
    size = (sum(sizes) if op == "not" else
            3 + 2 * sum(sizes) if op == "iff" else  # (a & b) | (!a & !b)
            1 + sum(sizes))
    if size > MAX_NORMAL_FORM_SIZE:
        offset = positions[path]
        raise LimitExceeded(f"the formula's negation normal form has more than {MAX_NORMAL_FORM_SIZE} "
                            f"operators and propositions at position {offset} (each `<->` "
                            "doubles its operands)", position=offset, limit=MAX_NORMAL_FORM_SIZE)
    return size


def parse_with_positions(text: str) -> tuple[tuple, dict[tuple, int]]:
    """The AST of `text` and the 0-based offset of every sub-formula's operator (or proposition,
    or constant) token, keyed by its path of argument numbers from the root (`()` is the root)."""
    if not isinstance(text, str):
        raise FormulaError("a formula must be a string")
    if len(text) > MAX_FORMULA_LENGTH:
        raise LimitExceeded(f"a formula of {len(text)} characters, more than the "
                            f"{MAX_FORMULA_LENGTH} allowed", position=MAX_FORMULA_LENGTH,
                            limit=MAX_FORMULA_LENGTH)
    return _Parser(text).parse()


def parse(text: str) -> tuple:
    """The AST of `text`; a syntax error raises FormulaError naming the position and what was
    expected there."""
    return parse_with_positions(text)[0]


# --- printer ---------------------------------------------------------------------------------


def to_text(ast: tuple) -> str:
    """The canonical ASCII text, Spot-like with spaces: `F (p1 & F p2)`, `F p1 | (F p2 & F p3)`.
    A binary child of a different binary operator is parenthesised (also where precedence would
    not need it, for readability); chains of one associative operator (`&`, `|`) print flat."""
    op = ast[0]
    if op == "prop":
        return ast[1]
    if op in CONSTANTS:
        return op
    if op in UNARY:
        child = ast[1]
        inner = to_text(child)
        if child[0] in BINARY:
            inner = f"({inner})"
        return f"{_ASCII[op]}{inner}" if op == "not" else f"{_ASCII[op]} {inner}"
    left, right = ast[1], ast[2]
    return f"{_operand(op, left, 'left')} {_ASCII[op]} {_operand(op, right, 'right')}"


def _operand(op: str, child: tuple, side: str) -> str:
    text = to_text(child)
    if child[0] not in BINARY:
        return text
    flat = child[0] == op and (op in ("and", "or") or (side == "right") == (op in _RIGHT_ASSOCIATIVE))
    return text if flat else f"({text})"


# --- terms -----------------------------------------------------------------------------------


def to_term(ast: tuple):
    """The Prolog term of the AST: `prop(p1)`, `true`, `and(A, B)`, ... (kb.engine values)."""
    op = ast[0]
    if op == "prop":
        return Compound("prop", ast[1])
    if op in CONSTANTS:
        return op
    if op in UNARY or op in BINARY:
        return Compound(op, *(to_term(child) for child in ast[1:]))
    raise ValueError(f"not an LTL AST node: {ast!r}")


def from_term(term) -> tuple:
    """The AST of a Prolog term as kb.engine returns it (the inverse of `to_term`)."""
    if term in CONSTANTS:
        return (term,)
    if isinstance(term, Compound):
        if term.name == "prop" and len(term.args) == 1 and isinstance(term.args[0], str):
            return ("prop", str(term.args[0]))
        arity = 1 if term.name in UNARY else 2 if term.name in BINARY else None
        if arity == len(term.args):
            return (term.name, *(from_term(arg) for arg in term.args))
    raise ValueError(f"not an LTL term: {term!r}")


def propositions(ast: tuple) -> set[str]:
    """The proposition names occurring in the AST."""
    if ast[0] == "prop":
        return {ast[1]}
    found: set[str] = set()
    for child in ast[1:]:
        found |= propositions(child)
    return found


# --- normalisation (through Prolog) ----------------------------------------------------------


def _engine():
    """The process's SWI-Prolog (kb/engine.py), started by the first call."""
    from kb.engine import get_engine

    return get_engine()


def normalize(text: str, known_props=None) -> tuple:
    """Parse `text`, check its propositions against `known_props` (when given) and its co-safety,
    and return its negation normal form. Raises FormulaError naming the position in `text` of an
    unknown proposition or of the operator that breaks co-safety."""
    return _normalize(text, None if known_props is None else frozenset(known_props))


@lru_cache(maxsize=256)
def _normalize(text: str, known_props: frozenset | None) -> tuple:
    """`normalize`, remembered: it depends on its arguments alone (the AST is immutable), and a
    service asked for the same task over and over parses it once. A few hundred entries: one
    may hold a formula of MAX_FORMULA_LENGTH and the names of MAX_REGIONS regions."""
    ast, positions = parse_with_positions(text)
    if known_props is not None:
        known = set(known_props)
        for path, node in _nodes(ast):
            if node[0] == "prop" and node[1] not in known:
                offset = positions[path]
                names = ", ".join(sorted(known)[:20]) or "none"
                if len(known) > 20:
                    names += f", … ({len(known)} in all)"
                raise FormulaError(f"unknown proposition {node[1]!r} at position {offset} (the "
                                   f"scene's regions: {names})", offset, text)
    engine = _engine()
    term = to_term(ast)
    (verdict,) = engine.once("ltl", "cosafe", term, Var())
    if verdict != "ok":
        raise _cosafety_error(verdict, positions, text)
    (nnf,) = engine.once("ltl", "nnf", term, Var())
    return from_term(nnf)


def satisfies(trace, ast: tuple) -> bool:
    """Whether `trace` (region names, "" for none) satisfies the formula `ast` under the
    finite-trace semantics (Prolog `ltl:satisfies/2`; consecutive repeats collapse)."""
    return _engine().once("ltl", "satisfies", list(trace), to_term(ast)) is not None


def simplify(ast: tuple, nonvalid) -> tuple | None:
    """The paper's simplification (Prolog `ltl:simplify/3`) of the NNF `ast` for the nonvalid
    propositions; None when the formula is infeasible."""
    (psi,) = _engine().once("ltl", "simplify", to_term(ast), sorted(nonvalid), Var())
    return None if psi == "null" else from_term(psi)


def _nodes(ast, path=()):
    """Every sub-formula of `ast` with its path of argument numbers, root first."""
    yield path, ast
    if ast[0] in UNARY or ast[0] in BINARY:
        for i, child in enumerate(ast[1:], start=1):
            yield from _nodes(child, path + (i,))


_NNF_READING = {"always": "always (G)", "release": "release (R)"}


def _cosafety_error(verdict, positions, text) -> FormulaError:
    """The message for `not_cosafe(SourceOp, NNFOp, Path, Why)` from ltl:cosafe/2."""
    source_op, nnf_op, path, why = verdict.args
    offset = positions[tuple(path)]
    reading = "" if source_op == nnf_op else f", which is {_NNF_READING[nnf_op]} in negation normal form,"
    reasons = {
        "not_top_level": "co-safe formulas allow G only as a top-level conjunct G ψ",
        "not_propositional": "the operand of a top-level G must be propositional (no X F G U R)",
        "release": "co-safe formulas have no release (R)",
    }
    return FormulaError(f"'{_ASCII[source_op]}' at position {offset}{reading} breaks co-safety: "
                        f"{reasons[why]}", offset, text)
