"""Machine instructions per knowledge-base call on scenario A, counted by valgrind: a measure that
the load of a shared machine does not move, for comparing two versions of the code.

    .venv/bin/python bench/bench_kb_instructions.py [--calls 300] [--only inference,validity] [--json]

bench/bench_kb.py's calls (the same states), each counted by running this script's worker under
`valgrind --tool=callgrind`: once with no call after the set-up and once per call name with
`--calls` of them; instructions per call = the difference / calls. Counts include Python, the
bridge and SWI-Prolog alike. Wall-clock times on this machine moved by 2x within minutes in
session 3; these counts repeat to well under 1 %. Needs valgrind (Debian package `valgrind`);
each run takes about a minute, valgrind running the code some 50 times slower.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

NAMES = ("evaluate", "inference", "inference_with_previous", "validity")


def worker(name: str | None, calls: int, scene_path: str) -> None:
    """Set up as bench_kb.py does, make every call once, then `calls` calls of `name`."""
    from bench_kb import kb_calls
    from kb.local import LocalKnowledgeBase
    from kb.scene_files import load_scene

    scene = load_scene(scene_path)
    kb = LocalKnowledgeBase()
    measured = kb_calls(scene, kb, kb.load(scene))
    for call in measured.values():
        call()
    for _ in range(calls if name else 0):
        measured[name]()


def instructions(name: str | None, calls: int, scene_path: str) -> int:
    """Instructions of one worker run under callgrind."""
    command = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
               __file__, "--worker", name or "-", "--calls", str(calls), "--scene", scene_path]
    done = subprocess.run(command, capture_output=True, text=True, cwd=HERE.parent)
    found = re.search(r"Collected : (\d+)", done.stderr)
    if done.returncode != 0 or not found:
        raise RuntimeError(f"valgrind run failed ({done.returncode}): {done.stderr[-2000:]}")
    return int(found.group(1))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--only", default=",".join(NAMES), help="calls to count, comma-separated")
    parser.add_argument("--scene", default=str(HERE.parent / "scenes" / "scenario-a.yaml"))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.worker:
        worker(None if args.worker == "-" else args.worker, args.calls, args.scene)
        return 0
    names = [n for n in args.only.split(",") if n]
    unknown = sorted(set(names) - set(NAMES))
    if unknown:
        parser.error(f"--only: unknown call {unknown[0]!r} (known: {', '.join(NAMES)})")
    if shutil.which("valgrind") is None:
        print("valgrind is not installed (Debian: apt-get install valgrind)", file=sys.stderr)
        return 3
    base = instructions(None, 0, args.scene)
    results = {}
    for name in names:
        results[name] = (instructions(name, args.calls, args.scene) - base) / args.calls
        if not args.json:
            print(f"  {name:<24} {results[name] / 1e6:.3f} million instructions per call", flush=True)
    if args.json:
        print(json.dumps({"calls": args.calls, "setup_instructions": base,
                          "instructions_per_call": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
