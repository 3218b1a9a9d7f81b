"""`ontoplan plan SCENE`: Algorithm 3, certified by replay (docs/CONTRACT.md, section 3).

Exit codes: 0 solved, 1 no solution within the time limit, 2 the formula is infeasible for the
scene, 3 bad input, 4 the knowledge service (`--kb-url`) could not be reached. Progress (elapsed
time, tree size, the lead's regions, the automaton distance to acceptance) goes to stderr: one
line rewritten in place on a terminal, a line per report otherwise.
"""

from __future__ import annotations

import sys
from typing import TextIO

from kb.errors import BadInput, LimitExceeded
from kb.limits import MAX_ROBUSTNESS_WORLDS, check_seed
from ontoplan.commands import check_out_dir
from planner_backend.plan import PLANNERS


#: What a solved plan writes into --out (planner_backend/plan.py).
OUT_FILES = ("trajectory.json", "plan.png", "plan.gif")


def register(subparsers):
    cmd = subparsers.add_parser("plan", help="plan a trajectory satisfying an LTL formula",
                                description=__doc__)
    cmd.add_argument("scene", metavar="SCENE", help="scene file (YAML, JSON or OWL)")
    cmd.add_argument("--formula", default=None, metavar="F", help="the task (default: the scene's)")
    cmd.add_argument("--seed", type=int, default=0, help="random seed (0)")
    cmd.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                     help="planning time limit in seconds (60)")
    cmd.add_argument("--no-knowledge", action="store_true",
                     help="the simple physics-based planner: contact with movable bodies allowed "
                          "from anywhere")
    cmd.add_argument("--planner", default="ltl", choices=PLANNERS,
                     help="ltl (Algorithm 3, default) or an OMPL control planner")
    cmd.add_argument("--kb-url", default=None, metavar="URL",
                     help="use the HTTP knowledge service at URL instead of the in-process one")
    cmd.add_argument("--out", default=None, metavar="DIR",
                     help="write trajectory.json, plan.png and plan.gif here (default: trajectory.json "
                          "alone, into out/<scene>)")
    cmd.add_argument("--quiet", action="store_true", help="no progress on stderr")
    cmd.add_argument("--robustness", type=int, default=None, metavar="N",
                     help="also replay the plan open-loop in N true worlds sampled from the error "
                          "model below, and report the share that still accepts it")
    add_error_options(cmd)
    cmd.set_defaults(run=run)
    return cmd


def add_error_options(cmd):
    """The error model's options (planner_backend/execution/model_error.py), shared with `execute`."""
    cmd.add_argument("--model-error", type=float, default=0.1, metavar="REL",
                     help="relative error of every movable body's mass and friction and of the "
                          "robot's force: each scaled by 1 + U(-REL, REL) (0.1)")
    cmd.add_argument("--pose-error", type=float, default=0.02, metavar="M",
                     help="initial positions of the movable bodies and the robot shifted by up to "
                          "M metres (0.02)")
    cmd.add_argument("--actuation-error", type=float, default=None, metavar="REL",
                     help="relative error of the robot's force alone (default: --model-error)")


def error_model(args):
    """The ErrorModel of the parsed options; BadInput names the option at fault."""
    from planner_backend.execution.model_error import ErrorModel

    actuation = args.model_error if args.actuation_error is None else args.actuation_error
    return ErrorModel.checked(mass=args.model_error, friction=args.model_error, pose=args.pose_error,
                              actuation=actuation,
                              names={"mass": "--model-error", "friction": "--model-error",
                                     "pose": "--pose-error",
                                     "actuation": "--model-error" if args.actuation_error is None
                                     else "--actuation-error"})


class ProgressLine:
    """Planner progress on a stream: rewritten in place on a terminal, appended otherwise."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.in_place = self.stream.isatty()
        self.width = 0

    def __call__(self, report: dict):
        lead = " ".join(letter or "∅" for letter in report.get("lead", [])) or "-"
        distance = report.get("distance")
        self.write(f"{report.get('elapsed', 0.0):6.1f} s  tree {report.get('tree_size', 0):6d}  "
                   f"distance {'-' if distance is None else distance}  lead {lead}")

    def write(self, text: str):
        """Show one line of progress."""
        if self.in_place:
            self.stream.write("\r" + text.ljust(self.width))
            self.width = max(self.width, len(text))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self):
        if self.in_place and self.width:
            self.stream.write("\n")
            self.stream.flush()


def remote_knowledge_base(url: str | None):
    """The knowledge service of `--kb-url`, or None for the in-process knowledge base (which the
    planner then makes: without the option, and only then, this process starts SWI-Prolog)."""
    if url is None:
        return None
    from kb.remote import RemoteKnowledgeBase  # lazily: only this option needs the HTTP client

    try:
        return RemoteKnowledgeBase(url)
    except BadInput as exc:
        if exc.where != "url":  # $ONTOPLAN_KB_TIMEOUT, named as it is
            raise
        raise BadInput(exc.reason, "--kb-url") from None


def run(args):
    from kb.scene_files import load_scene
    from planner_backend.plan import run_plan

    if not args.time_limit > 0:
        raise BadInput(f"must be > 0, got {args.time_limit}", "--time-limit")
    check_seed(args.seed, "--seed")
    if args.robustness is not None and args.robustness < 1:
        raise BadInput(f"must be a positive number of worlds, got {args.robustness}", "--robustness")
    if args.robustness is not None and args.robustness > MAX_ROBUSTNESS_WORLDS:
        raise LimitExceeded(f"{args.robustness} worlds, more than the {MAX_ROBUSTNESS_WORLDS} allowed",
                            "--robustness", limit=MAX_ROBUSTNESS_WORLDS)
    model = error_model(args) if args.robustness is not None else None
    scene = load_scene(args.scene)
    if model is not None:
        from planner_backend.execution.model_error import check_scene

        check_scene(scene, "--robustness")
    out_dir = args.out if args.out is not None else f"out/{scene.name}"
    check_out_dir(out_dir, "--out", OUT_FILES)
    progress = None if args.quiet else ProgressLine()
    kb = remote_knowledge_base(args.kb_url)
    try:
        result = run_plan(scene, formula=args.formula, seed=args.seed, time_limit=args.time_limit,
                          knowledge=not args.no_knowledge, planner=args.planner,
                          kb=kb, out_dir=out_dir, pictures=args.out is not None, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    if model is not None and result["solved"]:
        from planner_backend.execution.worlds import under_model_error

        result.update(under_model_error(scene, result["trajectory"], model, robustness_worlds=args.robustness,
                                        seed=args.seed, kb=kb))
    return result, result["exit_code"]


def render(result: dict) -> str:
    """A short human-readable account of the plan."""
    if result["exit_code"] == 2:
        return f"infeasible: {result['formula']} cannot be satisfied in this scene"
    lines = [f"formula     {result['formula']}"]
    if result["simplified"] != result["formula"]:
        lines.append(f"simplified  {result['simplified']}")
    if not result["solved"]:
        lines.append(f"no solution within the time limit ({result.get('reason')}), "
                     f"tree {result['tree_size']} nodes")
        return "\n".join(lines)
    trace = " → ".join(letter or "∅" for letter in result["trace"])
    lines += [f"solved in   {result['planning_time']:.2f} s ({result['tree_size']} tree nodes, "
              f"{result['kb_queries']} knowledge queries)",
              f"trace       {trace}",
              f"certified   {'yes' if result['certified'] else 'NO'}",
              f"pushes      {result['pushes']} steps, path {result['path_length']:.2f} m"]
    robust = result.get("robustness")
    if robust is not None:
        lines.append(f"robustness  {robust['accepted']}/{robust['worlds']} worlds accept the plan "
                     f"open-loop ({describe_error(robust['model_error'])})")
    lines += [f"{name:<11} {result[name]}" for name in ("trajectory", "picture", "animation")
              if result[name] is not None]  # the pictures only when drawn (--out)
    return "\n".join(lines)


def describe_error(model: dict) -> str:
    """`±10 % mass, ±10 % friction, ±10 % force, 2 cm poses` for an error model's JSON."""
    parts = [f"±{model[key] * 100:g} % {name}" for key, name in
             (("mass", "mass"), ("friction", "friction"), ("actuation", "force")) if model[key]]
    if model["pose"]:
        parts.append(f"{model['pose'] * 100:g} cm poses")
    return ", ".join(parts) or "no error"
