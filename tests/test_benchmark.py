"""The benchmark suite: OMPL logs that OMPL's parser accepts, runs isolated in processes, Dask."""

import json
import sqlite3
from datetime import datetime, timezone

import pytest

from kb.errors import BadInput
from ontoplan.cli import main as cli_main
from planner_backend.bench.pool import run_specs
from planner_backend.bench.run import RunSpec, execute_run
from planner_backend.bench.campaign import run_campaign, summarize
from planner_backend.bench.ompl_log import PLANNER_STATUS, format_log
from planner_backend.bench.planner_arena import build_database

#: A robot next to its one region in an open room: every configuration solves it in a moment.
TINY = {
    "name": "tiny",
    "workspace": [0.0, 0.0, 3.0, 3.0],
    "robot": {"model": "sphere", "radius": 0.2, "mass": 1.0, "start": [1.0, 1.5, 0.0],
              "max_force": 10.0, "max_speed": 1.0},
    "bodies": [{"name": "box-1", "movable": True, "mass": 1.0, "friction": 0.5,
                "box": {"center": [2.5, 2.5], "size": [0.4, 0.4], "height": 0.3}}],
    "regions": [{"name": "p1", "polygon": [[1.6, 1.2], [2.2, 1.2], [2.2, 1.8], [1.6, 1.8]]}],
    "formula": "F p1",
}


def record(config, run, *, solved, time, status=None, progress=(), **extra):
    """A run record as execute_run returns it."""
    base = {"scene": "tiny", "config": config, "run": run, "seed": 1 + run, "solved": solved,
            "status": status or ("Exact solution" if solved else "Timeout"), "time": time,
            "wall_time": time + 1.5, "tree_size": 40 * (run + 1), "iterations": 100,
            "kb_queries": 7, "pushes": 1 if solved else None,
            "path_length": 2.5 if solved else None, "certified": solved, "memory": 180.0,
            "progress": list(progress), "reason": None if solved else "timeout", "error": None}
    return {**base, **extra}


def query(db, sql, *args):
    with sqlite3.connect(db) as conn:
        return conn.execute(sql, args).fetchall()


def test_log_is_read_by_ompl_benchmark_statistics(tmp_path):
    records = [
        record("knowledge", 0, solved=True, time=1.25, progress=[(0.5, 10), (0.5, 11), (1.0, 30)]),
        record("knowledge", 1, solved=False, time=5.0),
        record("no-knowledge", 0, solved=True, time=3.5, progress=[(0.5, 12)]),
        record("no-knowledge", 1, solved=False, time=0.7, status="Crash", tree_size=None,
               error="exit status -9"),
    ]
    log = tmp_path / "tiny.log"
    log.write_text(format_log(TINY, records, configs=["knowledge", "no-knowledge"], time_limit=5.0,
                              runs=2, seed=1, machine="2 cores, test CPU", total_time=12.0,
                              started_at=datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone.utc)))
    db = build_database([log], tmp_path / "benchmark.db")

    [(name, runcount, timelimit, seed, bodies, movable, regions, version)] = query(
        db, "SELECT name, runcount, timelimit, seed, bodies, movable_bodies, regions, version "
            "FROM experiments")
    assert (name, runcount, timelimit, seed) == ("tiny", 2, 5.0, "1")
    assert (bodies, movable, regions) == (1, 1, 1)
    assert version.startswith("ontoplan ")
    rows = query(db, "SELECT p.name, r.solved, r.status, r.time, r.graph_states, r.pushes, "
                     "r.solution_length, r.certified, r.seed FROM runs r "
                     "JOIN plannerConfigs p ON r.plannerid = p.id ORDER BY r.id")
    assert rows == [
        ("knowledge", 1, PLANNER_STATUS.index("Exact solution"), 1.25, 40, 1, 2.5, 1, 1),
        ("knowledge", 0, PLANNER_STATUS.index("Timeout"), 5.0, 80, None, None, 0, 2),
        ("no-knowledge", 1, PLANNER_STATUS.index("Exact solution"), 3.5, 40, 1, 2.5, 1, 1),
        ("no-knowledge", 0, PLANNER_STATUS.index("Crash"), 0.7, None, None, None, 0, 2),
    ]
    assert query(db, "SELECT settings FROM plannerConfigs WHERE name = 'no-knowledge'") == \
        [("knowledge = 0\n;planner = ltl\n;",)]
    # progress samples, duplicate times dropped, keyed to their run
    assert query(db, "SELECT r.seed, g.time, g.graph_states FROM progress g "
                     "JOIN runs r ON g.runid = r.id ORDER BY r.id, g.time") == \
        [(1, 0.5, 10), (1, 1.0, 30), (1, 0.5, 12)]
    assert query(db, "SELECT description FROM enums WHERE name = 'status' AND value = 7") == [("Crash",)]
    # the view Planner Arena reads: success rate and mean time per configuration
    best = dict(query(db, "SELECT p.name, b.avg_solved FROM bestPlannerConfigs b "
                          "JOIN plannerConfigs p ON b.plannerid = p.id"))
    assert best == {"knowledge": 0.5, "no-knowledge": 0.5}


def test_summary_statistics_are_over_solved_runs():
    records = [record("knowledge", i, solved=t is not None, time=t or 5.0)
               for i, t in enumerate([1.0, 2.0, 6.0, None])]
    [result] = summarize(records, ["tiny"], ["knowledge"])
    assert result["runs"] == 4 and result["solved"] == 3 and result["success_rate"] == 0.75
    assert result["time_median"] == 2.0 and result["time_mean"] == 3.0
    assert result["pushes_median"] == 1 and result["path_length_median"] == 2.5


def test_a_run_past_its_deadline_is_killed_and_recorded_unsolved():
    """The watchdog kills a run that has not answered by its deadline, whatever it is doing: here
    the deadline (1.25 x 0.01 s) is far below the process's start-up, so the run is still
    importing when it is killed, as a hung run would be."""
    spec = RunSpec(TINY, "knowledge", 0, 1, time_limit=0.01, grace=0.0)
    result = execute_run(spec)
    assert (result["solved"], result["status"], result["reason"]) == (False, "Crash", "crash")
    assert result["error"] == "no answer within 0 s; killed"
    assert result["wall_time"] >= spec.deadline  # it was given its deadline, then killed


def test_bad_campaign_is_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(BadInput, match="--configs"):
        run_campaign([TINY], configs=["knowledge", "magic"], out_dir=out)
    with pytest.raises(BadInput, match="--runs"):
        run_campaign([TINY], runs=0, out_dir=out)
    with pytest.raises(BadInput, match="SCENE.*no formula"):
        run_campaign([{**TINY, "formula": None}], out_dir=out)
    with pytest.raises(BadInput, match="given twice"):
        run_campaign([TINY, TINY], out_dir=out)
    assert not out.exists()


def test_cli_refuses_a_bad_configuration_with_exit_3(tmp_path, capsys):
    out = tmp_path / "out"
    code = cli_main(["bench", "--generate", "rooms=2", "--configs", "knowledge,magic",
                     "--out", str(out), "--json"])
    assert code == 3
    assert json.loads(capsys.readouterr().out)["error"]["where"] == "--configs"
    assert not out.exists()


def test_small_campaign_through_the_cli(tmp_path, capsys):
    scene = tmp_path / "tiny.json"
    scene.write_text(json.dumps(TINY))
    out = tmp_path / "out"
    code = cli_main(["bench", str(scene), "--runs", "2", "--time-limit", "5", "--workers", "2",
                     "--configs", "knowledge,no-knowledge", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {r["config"]: (r["runs"], r["solved"]) for r in summary["results"]} == \
        {"knowledge": (2, 2), "no-knowledge": (2, 2)}
    assert summary["log"] == str(out / "tiny.log") and (out / "benchmark.png").stat().st_size > 0
    records = json.loads((out / "runs.json").read_text())
    assert sorted((r["config"], r["seed"]) for r in records) == \
        [("knowledge", 1), ("knowledge", 2), ("no-knowledge", 1), ("no-knowledge", 2)]
    # the database that OMPL's parser built holds exactly these runs
    rows = query(summary["db"], "SELECT p.name, r.seed, r.solved, r.time, r.graph_states, r.certified "
                                "FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id")
    assert sorted(rows) == sorted((r["config"], r["seed"], int(r["solved"]), r["time"],
                                   r["tree_size"], int(r["certified"])) for r in records)
    assert all(r["certified"] for r in records)


def test_cli_benchmarks_a_generated_family_scene(tmp_path, capsys):
    from kb.scene import scene_from_dict
    from kb.scene_files import load_scene
    from planner_backend.bench.scenegen import family_scene

    out = tmp_path / "out"
    code = cli_main(["bench", "--generate", "turned=3", "--runs", "1", "--time-limit", "20",
                     "--configs", "knowledge", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [(r["scene"], r["solved"], r["certified"]) for r in summary["results"]] == [("turned-3", 1, 1)]
    # the scene is kept beside the results, and is the family's variant 3
    assert load_scene(out / "scenes" / "turned-3.yaml") == scene_from_dict(family_scene("turned", 3))


def test_a_crashing_run_is_recorded_unsolved_and_the_others_go_on():
    # 64 MB of address space: the run's process dies while importing the planner
    crashing = RunSpec(TINY, "knowledge", 0, 1, time_limit=5.0, memory_limit_mb=64)
    normal = RunSpec(TINY, "knowledge", 1, 2, time_limit=5.0)
    crashed, solved = run_specs([crashing, normal], workers=2)
    assert crashed["solved"] is False and crashed["status"] == "Crash"
    assert "exit status" in crashed["error"] and crashed["tree_size"] is None
    assert solved["solved"] is True and solved["error"] is None


def test_dask_local_cluster_runs_a_campaign(tmp_path):
    scenes = [TINY, {**TINY, "name": "tiny-2"}]
    summary = run_campaign(scenes, configs=["knowledge"], runs=1, time_limit=2.0, out_dir=tmp_path,
                           workers=2, scheduler="local", progress_stream=None)
    assert summary["engine"] == "dask (LocalCluster)"
    assert [(r["scene"], r["runs"], r["solved"], r["crashed"]) for r in summary["results"]] == \
        [("tiny", 1, 1, 0), ("tiny-2", 1, 1, 0)]
    assert query(summary["db"], "SELECT e.name, count(*) FROM runs r JOIN experiments e "
                                "ON r.experimentid = e.id GROUP BY e.name") == [("tiny", 1), ("tiny-2", 1)]
