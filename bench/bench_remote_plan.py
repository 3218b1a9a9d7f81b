"""Planning through the knowledge service (`ontoplan plan --kb-url`) against the in-process
knowledge base, on the same seeds (target: within 1.5x of the in-process time).

    .venv/bin/python bench/bench_remote_plan.py [--scene scenes/scenario-b.yaml] [--seeds 1-10] [--json]

Starts one `ontoplan serve` on a free loopback port, then plans every seed twice, in-process and
remote, alternating which goes first, each as its own `ontoplan plan` process. The planner is
deterministic for a seed, so identical knowledge answers give identical plans: every pair is
checked for the same trace, tree size, iterations, pushes and knowledge queries. Reports the
planning-time ratio remote / in-process per seed and its median, and the same of the commands'
wall times (start-up, SWI-Prolog's for the in-process one, certification and pictures included).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_http import ROOT, TOKEN, start_server  # noqa: E402

TARGET_RATIO = 1.5
#: what must agree between an in-process and a remote plan of one seed
SAME = ("solved", "trace", "tree_size", "iterations", "pushes", "kb_queries", "certified")


def plan(scene: str, seed: int, kb_url: str | None) -> dict:
    """One `ontoplan plan --json` process; its plan JSON, with the process's `wall` seconds."""
    command = [str(Path(sys.executable).parent / "ontoplan"), "plan", scene, "--seed", str(seed),
               "--json", "--quiet"]
    if kb_url:
        command += ["--kb-url", kb_url]
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT,
                          env=dict(os.environ, ONTOPLAN_API_TOKEN=TOKEN))
    wall = time.monotonic() - started
    if done.returncode not in (0, 1):
        raise RuntimeError(f"ontoplan plan failed ({done.returncode}): {done.stderr[-2000:]}")
    return {**json.loads(done.stdout), "wall": wall}


def seeds(text: str) -> list[int]:
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="scenes/scenario-b.yaml")
    parser.add_argument("--seeds", type=seeds, default=seeds("1-10"), help="a seed or a range (1-10)")
    parser.add_argument("--threads", type=int, default=8, help="the server's threads")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    rows = []
    with tempfile.TemporaryDirectory() as data_dir:
        server, url = start_server(data_dir, args.threads)
        try:
            plan(args.scene, args.seeds[0], url)  # stores the scene in the service: not measured
            for i, seed in enumerate(args.seeds):
                order = (None, url) if i % 2 == 0 else (url, None)
                found = {where: plan(args.scene, seed, where) for where in order}
                local, remote = found[None], found[url]
                differ = [k for k in SAME if local.get(k) != remote.get(k)]
                rows.append({"seed": seed, "local_s": local["planning_time"], "remote_s": remote["planning_time"],
                             "ratio": remote["planning_time"] / local["planning_time"],
                             "local_wall_s": local["wall"], "remote_wall_s": remote["wall"],
                             "wall_ratio": remote["wall"] / local["wall"],
                             "kb_queries": local["kb_queries"], "identical": not differ, "differ": differ})
        finally:
            server.terminate()
            server.wait(timeout=30)

    ratio = statistics.median(r["ratio"] for r in rows)
    result = {"scene": args.scene, "rows": rows, "median_ratio": ratio,
              "median_local_s": statistics.median(r["local_s"] for r in rows),
              "median_remote_s": statistics.median(r["remote_s"] for r in rows),
              "median_wall_ratio": statistics.median(r["wall_ratio"] for r in rows),
              "median_local_wall_s": statistics.median(r["local_wall_s"] for r in rows),
              "median_remote_wall_s": statistics.median(r["remote_wall_s"] for r in rows),
              "all_identical": all(r["identical"] for r in rows), "target_ratio": TARGET_RATIO,
              "load_average": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{args.scene}: in-process vs --kb-url, one `ontoplan plan` process each")
        for r in rows:
            print(f"  seed {r['seed']:3d}  in-process {r['local_s']:.3f} s  remote {r['remote_s']:.3f} s  "
                  f"ratio {r['ratio']:.2f}  wall {r['local_wall_s']:.2f} / {r['remote_wall_s']:.2f} s "
                  f"ratio {r['wall_ratio']:.2f}  kb queries {r['kb_queries']}  "
                  f"{'identical' if r['identical'] else 'DIFFER: ' + ', '.join(r['differ'])}")
        verdict = "met" if ratio <= TARGET_RATIO else "MISSED"
        print(f"median ratio {ratio:.2f} (target <= {TARGET_RATIO}: {verdict}); medians in-process "
              f"{result['median_local_s']:.3f} s, remote {result['median_remote_s']:.3f} s; median wall "
              f"ratio {result['median_wall_ratio']:.2f} ({result['median_local_wall_s']:.2f} / "
              f"{result['median_remote_wall_s']:.2f} s); "
              f"answers {'identical' if result['all_identical'] else 'DIFFER'}")
    return 0 if result["all_identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
