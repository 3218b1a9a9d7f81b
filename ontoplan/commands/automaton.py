"""`ontoplan automaton --formula F [--props p1,p2,...] [--dot]`: the automaton the planner uses.

JSON (docs/CONTRACT.md, section 3): `{"states": n, "initial": i, "accepting": [...], "transitions":
[[from, letter, to], ...]}`, a letter being a region name or "" (in no region), a missing
transition meaning rejection; plus `formula` (its negation normal form), `letters`, `distance`
(least letters to acceptance per state) and, with --dot, `dot` (Graphviz text, printed alone
without --json).
"""

from __future__ import annotations


def register(sub):
    cmd = sub.add_parser("automaton", help="the deterministic automaton of a co-safe formula",
                         description=__doc__)
    cmd.add_argument("--formula", required=True, metavar="F", help="the LTL formula")
    cmd.add_argument("--props", default="", metavar="p1,p2,...",
                     help="letters for regions the formula does not mention")
    cmd.add_argument("--dot", action="store_true", help="Graphviz text of the automaton")
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from kb import ltl
    from planner_backend.search.automaton import build_automaton

    props = ltl.region_letters(args.props, "--props", none_allowed=False)
    nnf = ltl.normalize(args.formula)
    automaton = build_automaton(nnf, props)
    result = {"formula": ltl.to_text(nnf), **automaton.to_json()}
    if args.dot:
        result["dot"] = automaton.to_dot()
    return result, 0


def render(result) -> str:
    if "dot" in result:
        return result["dot"].rstrip("\n")
    lines = [f"automaton of {result['formula']}: {result['states']} states, initial "
             f"{result['initial']}, accepting {result['accepting']}"]
    lines += [f"  {source} --{letter or '∅'}--> {target}"
              for source, letter, target in result["transitions"]]
    return "\n".join(lines)
