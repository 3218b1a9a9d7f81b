"""`ontoplan execute SCENE`: a plan carried out closed-loop in sampled true worlds.

Plans in the scene (or takes `--plan trajectory.json`), then executes the plan in each of
`--worlds` true worlds sampled from the error model (planner_backend/execution/model_error.py): tracking it,
re-anchoring on roll-outs, re-planning from the observed state when the rest of the plan no
longer does the task (planner_backend/execution/executor.py), and judging the true trace against φ. The
same plan is also replayed blindly in the same worlds, for comparison. Exit codes as `plan`: 0
when every world succeeded, 1 when some did not (or no plan was found), 2 when the formula is
infeasible in the scene, 3 bad input.
"""

from __future__ import annotations

import json
import sys

from kb.errors import BadInput, LimitExceeded
from kb.files import FileTooLarge, read_regular_file
from kb.limits import MAX_SCENE_FILE_BYTES, check_seed
from ontoplan.commands.plan import (ProgressLine, add_error_options, describe_error, error_model,
                                    remote_knowledge_base)

#: The most worlds one command executes.
MAX_WORLDS = 10000


def register(subparsers):
    cmd = subparsers.add_parser("execute", help="execute a plan closed-loop in worlds with model error",
                                description=__doc__)
    cmd.add_argument("scene", metavar="SCENE", help="scene file (YAML, JSON or OWL)")
    cmd.add_argument("--plan", default=None, metavar="FILE",
                     help="the trajectory.json of `ontoplan plan` to execute (default: plan now)")
    cmd.add_argument("--worlds", type=int, default=10, metavar="N", help="true worlds to sample (10)")
    cmd.add_argument("--seed", type=int, default=0,
                     help="seeds the plan, the worlds and the re-plans (0)")
    cmd.add_argument("--formula", default=None, metavar="F",
                     help="the task (default: the plan's, or the scene's)")
    cmd.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                     help="planning time limit of the plan and of every re-plan, seconds (60)")
    cmd.add_argument("--kb-url", default=None, metavar="URL",
                     help="use the HTTP knowledge service at URL instead of the in-process one")
    cmd.add_argument("--no-knowledge", action="store_true",
                     help="plan and re-plan as the paper's planner without instantiated knowledge")
    cmd.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_error_options(cmd)
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from kb.scene_files import load_scene
    from planner_backend.execution.worlds import execute_in_worlds
    from planner_backend.execution.model_error import check_scene
    from planner_backend.system import knowledge_base

    if not args.time_limit > 0:
        raise BadInput(f"must be > 0, got {args.time_limit}", "--time-limit")
    if not 1 <= args.worlds <= MAX_WORLDS:
        raise BadInput(f"must be between 1 and {MAX_WORLDS}, got {args.worlds}", "--worlds")
    check_seed(args.seed, "--seed")
    model = error_model(args)
    scene = load_scene(args.scene)
    check_scene(scene, "SCENE")
    kb = knowledge_base(remote_knowledge_base(args.kb_url))
    progress = None if args.quiet else ProgressLine()
    try:
        if args.plan is not None:
            plan, head, planning_time = _given_plan(scene, args, kb), {"plan": {"given": args.plan}}, 0.0
        else:
            plan, head = _new_plan(scene, args, kb, progress)
            if plan is None:
                return {**head, **_nothing_executed(model, args.seed, not args.no_knowledge)}, head["plan"]["exit_code"]
            planning_time = head["plan"]["planning_time"]
        if progress is not None:
            progress.close()
            progress = WorldLine(args.worlds)
        result = execute_in_worlds(scene, plan, model, worlds=args.worlds, seed=args.seed, kb=kb,
                                   time_limit=args.time_limit, planning_time=planning_time,
                                   progress=progress, knowledge=not args.no_knowledge)
    finally:
        if progress is not None:
            progress.close()
    result = {**head, **result}
    return result, 0 if result["succeeded"] == result["worlds"] else 1


def _given_plan(scene, args, kb):
    from planner_backend.execution.worlds import plan_from_trajectory

    try:
        doc = json.loads(read_regular_file(args.plan, MAX_SCENE_FILE_BYTES).decode("utf-8"))
    except FileTooLarge as exc:
        raise LimitExceeded(str(exc), "--plan", limit=exc.limit) from None
    except FileNotFoundError:
        raise BadInput("no such file", "--plan") from None
    except RecursionError:  # json recurses once per level of nesting
        raise BadInput("cannot read a trajectory.json: nested too deep", "--plan") from None
    except (OSError, ValueError) as exc:  # undecodable, not JSON, an integer of over 4300 digits
        raise BadInput(f"cannot read a trajectory.json: {str(exc)[:200]}", "--plan") from None
    plan = plan_from_trajectory(scene, doc, "--plan", kb)
    if args.formula is not None:
        from dataclasses import replace

        from kb import ltl

        plan = replace(plan, formula=ltl.to_text(kb.normal_form(args.formula, scene.proposition_names)))
    return plan


def _new_plan(scene, args, kb, progress):
    """The plan of the scene (None when unsolved) and the output's head: the plan's JSON."""
    from planner_backend.execution.worlds import Plan
    from planner_backend.plan import solve_plan

    solution = solve_plan(scene, formula=args.formula, seed=args.seed, time_limit=args.time_limit, kb=kb,
                          progress=progress, knowledge=not args.no_knowledge)
    head = {"plan": solution.plan}
    if not solution.plan["solved"]:
        return None, head
    result = solution.result
    return Plan(solution.plan["formula"], result.controls, result.steps, solution.states), head


def _nothing_executed(model, seed: int, knowledge: bool) -> dict:
    """The execution fields when there was no plan to execute."""
    return {"formula": None, "knowledge": knowledge, "model_error": model.to_dict(), "seed": seed,
            "worlds": 0, "succeeded": 0,
            "open_loop_succeeded": 0, "replans": {"median": None, "max": None}, "time_median": None,
            "planning_time": None, "records": []}


class WorldLine:
    """Execution progress on stderr: one line per world (rewritten in place on a terminal)."""

    def __init__(self, worlds: int, stream=None):
        self.line = ProgressLine(stream if stream is not None else sys.stderr)
        self.worlds = worlds
        self.succeeded = 0

    def __call__(self, report: dict):
        self.succeeded += report["succeeded"]
        verdict = "succeeded" if report["succeeded"] else f"failed ({report['reason']})"
        self.line.write(f"world {report['world']}/{self.worlds}: {verdict}, open loop "
                        f"{'succeeded' if report['open_loop_succeeded'] else 'failed'}, "
                        f"{report['replans']} re-plans, {report['time']:.2f} s "
                        f"[{self.succeeded}/{report['world']} so far]")

    def close(self):
        self.line.close()


def render(result: dict) -> str:
    """The one-line summary."""
    plan = result["plan"]
    if "given" not in plan and not plan["solved"]:
        if plan["exit_code"] == 2:
            return f"infeasible: {plan['formula']} cannot be satisfied in this scene"
        return f"no plan within the time limit ({plan.get('reason')}): nothing executed"
    replans = result["replans"]
    planning = "" if "given" in plan else f", planning {plan['planning_time']:.2f} s"
    return (f"closed loop {result['succeeded']}/{result['worlds']} worlds succeeded, open loop "
            f"{result['open_loop_succeeded']}/{result['worlds']} ({describe_error(result['model_error'])}); "
            f"re-plans median {replans['median']:g}, max {replans['max']}; time median "
            f"{result['time_median']:.2f} s{planning}")
