"""`ontoplan bench`: the benchmark suite (docs/CONTRACT.md, section 3), see planner_backend.bench.campaign."""

from __future__ import annotations

from pathlib import Path

from kb.errors import BadInput
from kb.scene import scene_from_dict
from kb.scene_files import load_scene
from ontoplan.commands import check_out_dir
from ontoplan.commands.plan import remote_knowledge_base
from planner_backend.bench.run import CONFIGS, DEFAULT_GRACE
from planner_backend.bench.campaign import DEFAULT_CONFIGS, run_campaign, validate_campaign
from planner_backend.bench.scenegen import generated_scene, parse_generate, write_scene
from planner_backend.system import knowledge_base


def register(subparsers):
    cmd = subparsers.add_parser(
        "bench", help="benchmark planner configurations on scenes",
        description="Every scene x configuration x run, one seed and one process per run. Writes "
                    "OMPL benchmark logs (one per scene), their Planner Arena database, a plot and "
                    "summary.json into --out.")
    cmd.add_argument("scenes", nargs="*", metavar="SCENE", help="scene files (YAML, JSON or OWL)")
    cmd.add_argument("--runs", type=int, default=10, help="runs per scene and configuration (10)")
    cmd.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                     help="planning time limit per run, seconds (60)")
    cmd.add_argument("--configs", default=",".join(DEFAULT_CONFIGS),
                     help=f"comma-separated, from {','.join(CONFIGS)} (default: %(default)s)")
    cmd.add_argument("--out", default="out/bench", metavar="DIR", help="output directory (out/bench)")
    cmd.add_argument("--workers", type=int, default=None, metavar="N",
                     help="runs at a time (default: the number of cores)")
    cmd.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                     help="run on Dask: a scheduler address, or 'local' for a LocalCluster of "
                          "--workers workers (default: a local process pool)")
    cmd.add_argument("--generate", action="append", default=[], metavar="GENERATOR=N[,N...]",
                     help="add generated scenes (written to DIR/scenes/): rooms=N with N blocked "
                          "rooms, or FAMILY=V, variant V of a family of planner_backend.bench.scenegen "
                          "(flush, corridor, two-ways, series, turned, nonvalid; and clutter: "
                          "grid-tight, grid-open, clutter, aisle, where V@SIZE gives about SIZE "
                          "bodies)")
    cmd.add_argument("--seed", type=int, default=1, help="seed of run 0; run i uses seed + i (1)")
    cmd.add_argument("--memory-limit", type=float, default=None, metavar="MB",
                     help="address-space limit per run (default: none)")
    cmd.add_argument("--kb-url", default=None, metavar="URL",
                     help="every run asks the HTTP knowledge service at URL instead of its own "
                          "rule base")
    cmd.add_argument("--grace", type=float, default=DEFAULT_GRACE, metavar="S",
                     help="seconds a run may exceed 1.25 x the time limit before it counts as "
                          "hung and is killed (%(default)s)")
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    loaded = [load_scene(path) for path in args.scenes]
    scenes = [scene.to_dict() for scene in loaded]
    generated = [generated_scene(*scene) for spec in args.generate for scene in parse_generate(spec)]
    kb = knowledge_base(remote_knowledge_base(args.kb_url))
    # every run of a scene beyond a limit would fail alike: refused once, before the campaign
    for i, scene in enumerate(loaded):
        _check_task(scene, f"SCENE[{i}]", kb)
    for doc in generated:
        try:
            scene = scene_from_dict(doc)
        except BadInput as exc:
            raise BadInput(f"the generated scene {doc['name'][:80]!r} is bad input: {exc}", "--generate") from None
        _check_task(scene, "--generate", kb)
    configs = [c.strip() for c in args.configs.split(",") if c.strip()]
    validate_campaign(scenes + generated, configs, args.runs, args.time_limit, args.workers, args.seed,
                      grace=args.grace, memory_limit_mb=args.memory_limit)
    check_out_dir(args.out, "--out")
    for doc in generated:  # kept beside the results, so that a run can be repeated with `plan`
        write_scene(doc, Path(args.out) / "scenes" / f"{doc['name']}.yaml")
    summary = run_campaign(
        scenes + generated, configs=configs, runs=args.runs, time_limit=args.time_limit,
        out_dir=args.out, workers=args.workers, scheduler=args.scheduler, seed=args.seed,
        memory_limit_mb=args.memory_limit, grace=args.grace, kb_url=args.kb_url)
    return summary, 0


def _check_task(scene, where: str, kb) -> None:
    """Refuse (BadInput naming `where`) a scene whose task every run would refuse."""
    if scene.formula:
        try:
            kb.normal_form(scene.formula, scene.proposition_names)
        except BadInput as exc:
            raise BadInput(f"the task of scene {scene.name!r} is bad input: {exc}", where) from None


def _cell(value, fmt="{:.3g}"):
    return "-" if value is None else fmt.format(value)


def render(summary: dict) -> str:
    """The summary as a table, one row per scene and configuration."""
    header = f"{'scene':<14} {'config':<13} {'solved':>7} {'rate':>5} {'t median':>9} {'t mean':>8} " \
             f"{'pushes':>6} {'length':>7}"
    rows = [header, "-" * len(header)]
    for r in summary["results"]:
        rows.append(f"{r['scene']:<14} {r['config']:<13} {r['solved']:>3}/{r['runs']:<3} "
                    f"{r['success_rate']:>5.0%} {_cell(r['time_median']):>9} {_cell(r['time_mean']):>8} "
                    f"{_cell(r['pushes_median'], '{:g}'):>6} {_cell(r['path_length_median']):>7}")
    rows += ["", f"machine: {summary['machine']}", f"engine: {summary['engine']}",
             f"logs: {', '.join(summary['logs'])}", f"database: {summary['db']}",
             f"plot: {summary['plot']}"]
    return "\n".join(rows)
