"""The limits every input is held to (docs/CONTRACT.md, "Limits"), and the readers that keep them.

Each limit is checked before the work it bounds: a document is measured (depth, number of values,
digits of its integers) before anything walks it, a scene's lists are counted before their items
are validated, a formula's length before it is parsed. What breaks a limit raises
`kb.errors.LimitExceeded` naming the field or position and the limit, so the command line exits 3
and the service answers 422.

Why the readers: Python's `json` recurses once per nesting level (a body nested 100,000 deep is a
RecursionError) and turns an integer of 5000 digits into a ValueError from `int`; PyYAML expands
aliases by reference, so a 4 KB document can stand for 10⁹ values that any walk over it (even a
`repr` in an error message) visits one by one. `read_json` and `read_yaml` refuse all three with
a message; `shown` is the bounded `repr` that messages quote values with.
"""

from __future__ import annotations

import json
import re
import reprlib

import yaml

from kb.errors import BadInput, LimitExceeded

#: The largest scene file the command line reads, in bytes (the service takes bodies of 4 MiB).
MAX_SCENE_FILE_BYTES = 16 * 1024 * 1024
#: How deep a JSON or YAML document may nest its arrays and objects (a scene needs five levels).
MAX_DOCUMENT_DEPTH = 32
#: How many values (numbers, strings, arrays, objects, each alias counted where it is used) a
#: document may hold.
MAX_DOCUMENT_VALUES = 500_000
#: The most digits of an integer in a document (a float's range ends near 10³⁰⁸).
MAX_INTEGER_DIGITS = 309
#: Bodies and regions of one scene, and corners of one region's polygon.
MAX_BODIES = 10_000
MAX_REGIONS = 1_000
MAX_POLYGON_POINTS = 1_000
#: The largest magnitude of any number of a scene (coordinates, sizes, masses, forces, speeds).
MAX_MAGNITUDE = 1.0e6
#: The longest name of a scene (its id in the service), body or region, in characters.
MAX_NAME_LENGTH = 64
#: The longest formula, in characters, and how deep its operators may nest (every operator is a
#: level: `p1 | p2 | p3` is two deep, `F (p1 & F p2)` four).
MAX_FORMULA_LENGTH = 4_000
MAX_FORMULA_DEPTH = 200
#: The most operators and propositions of a formula's negation normal form: `a <-> b` is
#: `(a & b) | (!a & !b)`, so each `<->` doubles its operands and a chain of 25 stands for 10⁷.
MAX_NORMAL_FORM_SIZE = 20_000
#: The most states (formulas) of an automaton, clauses of one state's formula, and transitions
#: (states times letters, before minimisation) explored while progressing a formula:
#: `F q0 & ... & F qn` has 2^(n+1) states, `(q0 | q1) & ... & (q2n | q2n+1)` 2^(n+1) clauses.
MAX_AUTOMATON_STATES = 2_000
MAX_AUTOMATON_CLAUSES = 2_000
MAX_AUTOMATON_TRANSITIONS = 1_000_000

#: The largest random seed of a plan (numpy's and OMPL's seeds are unsigned 32-bit; the HTTP
#: schema has always said 2³¹ - 1).
MAX_SEED = 2**31 - 1
#: The most steps (controls times their steps) of a plan given to `execute --plan`: each is
#: replayed in physics before anything else is done with the plan.
MAX_PLAN_STEPS = 100_000
#: The most runs of `bench` per scene and configuration (its campaign lists every run first).
MAX_RUNS = 10_000
#: The most true worlds `plan --robustness` and a plan job's `robustness` replay a plan in.
MAX_ROBUSTNESS_WORLDS = 1000
#: The most true worlds a plan job may execute in (it replays its plan in MAX_ROBUSTNESS_WORLDS).
MAX_EXECUTION_WORLDS = 100
#: The largest time limit a plan job may ask for, in seconds.
MAX_PLAN_TIME = 600.0
#: The most answers and seconds of a goal of `/v1/query`.
MAX_QUERY_ANSWERS = 1000
MAX_QUERY_SECONDS = 10.0
#: The most contact checks of one `/v1/validity/batch` request.
MAX_VALIDITY_CHECKS = 1000


def check_seed(seed: int, where: str, runs: int = 1) -> None:
    """Refuse a seed outside 0..MAX_SEED, or whose `runs` consecutive seeds (run i seeded with
    `seed` + i) would leave it."""
    if not 0 <= seed <= MAX_SEED - (runs - 1):
        raise BadInput(f"expected a seed in 0..{MAX_SEED - (runs - 1)}, got {seed}", where)


_shown = reprlib.Repr()
_shown.maxlevel = 2
_shown.maxlist = _shown.maxtuple = _shown.maxdict = _shown.maxset = 4
_shown.maxstring = _shown.maxother = 60
_shown.maxlong = 40


def shown(value) -> str:
    """`repr(value)`, cut short: what an error message quotes of a value a client sent."""
    return _shown.repr(value)


def check_length(items, limit: int, where: str, what: str) -> None:
    """Refuse a list of more than `limit` items."""
    if len(items) > limit:
        raise LimitExceeded(f"{len(items)} {what}, more than the {limit} allowed", where, limit=limit)


# --- documents --------------------------------------------------------------------------------


def check_document(doc) -> None:
    """Refuse a parsed document nested deeper than MAX_DOCUMENT_DEPTH or holding more than
    MAX_DOCUMENT_VALUES values (aliases counted at every use), naming the deepest field. The walk
    is iterative and stops at the first limit it meets."""
    values = 1
    # containers still to look into: (container, depth, link), link = (parent's link, key) or
    # None for the root: the field's path, spelt out only for a message
    stack = [(doc, 0, None)] if isinstance(doc, (dict, list)) else []
    while stack:
        value, depth, link = stack.pop()
        if depth >= MAX_DOCUMENT_DEPTH:
            raise LimitExceeded(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels", _field(link),
                                limit=MAX_DOCUMENT_DEPTH)
        if type(value) is _Repeated:
            raise BadInput(f"the key {value.key!r} is given more than once in one object",
                           _field((link, value.key)))
        values += len(value)
        if values > MAX_DOCUMENT_VALUES:
            raise LimitExceeded(f"the document holds more than {MAX_DOCUMENT_VALUES} values",
                                _field(link) or "document", limit=MAX_DOCUMENT_VALUES)
        children = value.items() if isinstance(value, dict) else enumerate(value)
        stack.extend((child, depth + 1, (link, key)) for key, child in children
                     if isinstance(child, (dict, list)))


def _field(link) -> str:
    """`bodies[2].box.center` of the link (((((None, "bodies"), 2), "box"), "center")."""
    keys = []
    while link is not None:
        link, key = link
        keys.append(key)
    text = ""
    for key in reversed(keys):
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text


class _Repeated(dict):
    """An object of a document that names `key` more than once (holding the last value, as json
    and PyYAML do): check_document refuses it, naming the key's field, instead of one value being
    dropped without a word."""

    key = None


def _object(pairs: list) -> dict:
    """json's object_pairs_hook: the object, or a _Repeated one when a key repeats."""
    obj = dict(pairs)
    if len(obj) < len(pairs):
        seen = set()
        key = next(k for k, _ in pairs if k in seen or seen.add(k))
        obj = _Repeated(obj)
        obj.key = key
    return obj


def _bounded_int(digits: str) -> int:
    if len(digits.lstrip("-")) > MAX_INTEGER_DIGITS:
        raise _TooManyDigits()
    return int(digits)


class _TooManyDigits(ValueError):
    """An integer longer than MAX_INTEGER_DIGITS (raised inside json.loads, placed after it)."""


_LONG_INTEGER = re.compile(r"\d{%d,}" % (MAX_INTEGER_DIGITS + 1))
_STRING_OR_BRACKET = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]')


def read_json(text: str):
    """`json.loads(text)` within the document limits. A syntax error raises
    json.JSONDecodeError as json does; a limit, LimitExceeded with its position in the text."""
    try:
        doc = json.loads(text, parse_int=_bounded_int, object_pairs_hook=_object)
    except _TooManyDigits:
        found = _LONG_INTEGER.search(text)
        raise LimitExceeded(f"an integer of more than {MAX_INTEGER_DIGITS} digits",
                            position=found.start() if found else None,
                            limit=MAX_INTEGER_DIGITS) from None
    except RecursionError:
        raise _too_deep(text) from None
    check_document(doc)
    return doc


def _too_deep(text: str) -> LimitExceeded:
    """The refusal of a text whose brackets nest past MAX_DOCUMENT_DEPTH, at the first bracket
    beyond it (found by scanning the text only as far as that bracket)."""
    depth = 0
    for token in _STRING_OR_BRACKET.finditer(text):
        bracket = token.group()
        if bracket in "[{":
            depth += 1
            if depth > MAX_DOCUMENT_DEPTH:
                return LimitExceeded(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels",
                                     position=token.start(), limit=MAX_DOCUMENT_DEPTH)
        elif bracket in "]}":
            depth -= 1
    return LimitExceeded(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels", limit=MAX_DOCUMENT_DEPTH)


class _YamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader (libyaml's when present: it also stops flow collections nested past
    1000 levels) with integers bounded like read_json's."""


def _construct_bounded_int(loader, node):
    digits = loader.construct_scalar(node).replace("_", "")
    if len(digits.lstrip("+-")) > MAX_INTEGER_DIGITS and digits.lstrip("+-").isdigit():
        mark = node.start_mark
        raise LimitExceeded(f"an integer of more than {MAX_INTEGER_DIGITS} digits",
                            f"line {mark.line + 1}", limit=MAX_INTEGER_DIGITS)
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


_YamlLoader.add_constructor("tag:yaml.org,2002:int", _construct_bounded_int)


def _construct_unique_mapping(loader, node):
    """A mapping whose keys are given once each (keys brought in by a merge `<<` may be
    overridden, as YAML's merge says); a key given twice is refused at its line."""
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
            continue
        key = (key_node.tag, key_node.value)
        if key in seen:
            raise BadInput(f"the key {key_node.value[:80]!r} is given more than once in one mapping",
                           f"line {key_node.start_mark.line + 1}")
        seen.add(key)
    return yaml.constructor.SafeConstructor.construct_yaml_map(loader, node)


_YamlLoader.add_constructor("tag:yaml.org,2002:map", _construct_unique_mapping)


def read_yaml(text: str):
    """`yaml.safe_load(text)` within the document limits (aliases counted at every use). A
    syntax error raises yaml.YAMLError; a limit, LimitExceeded."""
    try:
        doc = yaml.load(text, Loader=_YamlLoader)
    except RecursionError:
        raise LimitExceeded(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels",
                            limit=MAX_DOCUMENT_DEPTH) from None
    check_document(doc)
    return doc

