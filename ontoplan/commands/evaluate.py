"""`ontoplan evaluate SCENE [--formula F]`: the reasoning of Algorithm 2, no planning.

Classifies the bodies of the scene's initial state, finds the nonvalid propositions (regions the
robot cannot reach) and simplifies the formula (default: the scene's own) for them. Exits 2
when the formula is infeasible for this scene.
"""

from __future__ import annotations

from kb.scene_files import load_scene


def register(sub):
    cmd = sub.add_parser("evaluate", help="classify the bodies, check and simplify the formula",
                         description=__doc__)
    cmd.add_argument("scene", metavar="SCENE", help="scene file (YAML, JSON or OWL)")
    cmd.add_argument("--formula", metavar="F", help="LTL formula (default: the scene's formula)")
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from kb.local import LocalKnowledgeBase  # starts SWI-Prolog: only when the command runs

    scene = load_scene(args.scene)
    kb = LocalKnowledgeBase()
    result = kb.evaluate(kb.load(scene), args.formula)
    return result, 0 if result["feasible"] else 2


def render(result) -> str:
    """The reasoning, readably: φ, why propositions are nonvalid, ψ, then the bodies."""
    lines = []
    if result["formula"] is None:
        lines.append("no formula (the scene has none; give one with --formula)")
    else:
        lines.append(f"formula     φ = {result['formula']}")
    for n in result["nonvalid"]:
        lines.append(f"nonvalid    {n['proposition']}: {n['reason']} ({n['detail']})")
    if not result["nonvalid"]:
        lines.append("nonvalid    none: every region is accessible")
    if result["formula"] is not None:
        lines.append(f"simplified  ψ = {result['simplified']}" if result["feasible"]
                     else "simplified  infeasible: no trace avoiding the nonvalid regions satisfies φ")
    lines.append("bodies")
    fixed = [name for name, b in result["bodies"].items()
             if b["class"] == "FixedBody" and not (b.get("immovable") or b.get("jammed"))]
    width = max((len(name) for name in result["bodies"] if name not in fixed), default=0)
    for name, body in result["bodies"].items():
        if name in fixed:
            continue
        if body.get("immovable"):
            lines.append(f"  {name:<{width}}  FixedBody (too heavy for this robot to push)")
            continue
        if body.get("jammed"):
            lines.append(f"  {name:<{width}}  FixedBody (jammed: no push can move it)")
            continue
        pushes = ", ".join(body["push_directions"]) or "none"
        lost = [f"{m['direction']} {m['reason']}" + (f" by {m['by']}" if "by" in m else "")
                for m in body["mregions"] if not m["active"]]
        touch = [m["direction"] for m in body["mregions"] if m["contact"]]
        lines.append(f"  {name:<{width}}  {body['class']}  push {pushes}"
                     + (f"  ({'; '.join(lost)})" if lost else "")
                     + (f"  touch {', '.join(touch) or 'none'}" if touch != body["push_directions"] else ""))
        lines.append(f"  {'':<{width}}  travel {', '.join(_travel(m) for m in body['mregions'])}")
    if fixed:
        lines.append(f"  fixed: {', '.join(fixed)}")
    return "\n".join(lines)


def _travel(mregion: dict) -> str:
    """A push's effect: how far it carries the body and which bodies along, what stops it,
    whether the robot can make it."""
    direction = mregion["direction"]
    along = f" with {', '.join(mregion['chain'])}" if mregion["chain"] else ""
    if mregion["useful"]:
        return f"{direction} {mregion['travel']:.2f} m{along}"
    if not mregion["active"]:
        return f"{direction} {mregion['travel']:.2f} m{along} without an mRegion"
    stopper = mregion["stopped_by"] or "the workspace edge"
    return f"{direction} blocked by {stopper}{along}"
