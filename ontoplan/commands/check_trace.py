"""`ontoplan check-trace --formula F --trace ",p1,,p2"`: does the trace satisfy the formula?

The trace is comma-separated region names, an empty item meaning "in no region"; consecutive
repeats collapse. Evaluated by the Prolog rule base (`ltl:satisfies/2`) under the finite-trace
semantics of docs/CONTRACT.md section 2. JSON: `{"satisfied": bool, "formula": φ in NNF, "trace":
[the letters as given]}`.
"""

from __future__ import annotations


def register(sub):
    cmd = sub.add_parser("check-trace", help="check a region trace against a formula",
                         description=__doc__)
    cmd.add_argument("--formula", required=True, metavar="F", help="the LTL formula")
    cmd.add_argument("--trace", required=True, metavar="TRACE",
                     help='comma-separated regions, "" (an empty item) for no region')
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from kb import ltl

    letters = ltl.region_letters(args.trace, "--trace", none_allowed=True)
    nnf = ltl.normalize(args.formula)
    satisfied = ltl.satisfies(letters, nnf)
    return {"satisfied": satisfied, "formula": ltl.to_text(nnf), "trace": letters}, 0


def render(result) -> str:
    verdict = "satisfies" if result["satisfied"] else "does not satisfy"
    shown = ", ".join(letter or "∅" for letter in result["trace"])
    return f"the trace [{shown}] {verdict} {result['formula']}"
