"""Memory of the service over many requests (issue 12's target: the resident set flat within
5 MB over 20,000 mixed requests after warm-up).

    .venv/bin/python bench/bench_memory.py                       # 8,000 warm-up, 20,000 measured
    .venv/bin/python bench/bench_memory.py --warmup 2000 --requests 5000 --json

One client sends, in turn, requests of every kind a service meets, most with something new in
them: evaluate of the stored scenario A with one of 300 formulas; evaluate of an inline scene
never seen before (a new scene for the rule base each time, so the cache of loaded scenes turns
over); inference at random poses; validity and validity batches touching bodies of new names
(new atoms); Prolog queries over new atoms; a new scene stored and deleted; bad requests (a
malformed body, a body nested too deep, an unknown scene, a formula that does not parse) and
`/health`. The server's resident set size (`/proc/PID/status`, VmRSS) is read every 1000
requests; the growth is the last reading minus the first one after the warm-up.

The new scenes are named afresh each time by default (`--names 0`), or take their names from a
pool of `--names N` (their robots start elsewhere each time, so each is still a new scene): a
service must not keep anything for good per scene name (kb/local.py names a loaded scene's
individuals by a reusable slot for this reason).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import tempfile
from pathlib import Path

import requests

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

from bench_http import TOKEN, start_server  # noqa: E402
from kb.limits import read_yaml  # noqa: E402

AUTH = {"Authorization": f"Bearer {TOKEN}"}


def rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def requests_of(scene: dict, rng: random.Random, names: int = 0):
    """An endless stream of (method, path, kwargs, expected statuses); new scenes are named from
    a pool of `names` (0: each a new name)."""
    formulas = [f"F p{1 + i % 4} & F (p{1 + (i + 1) % 4} | p{1 + (i + 2) % 4})" + " & F p1" * (i % 5)
                for i in range(300)]
    n = 0
    while True:
        n += 1
        word = f"w{n}x{rng.randrange(10**9)}"
        pose = [round(rng.uniform(1, 9), 3), round(rng.uniform(1, 9), 3), 0.0]
        state = {"robot": pose, "bodies": {"box-1": [round(rng.uniform(1, 2), 3), 3.5, 0.0]}}
        yield from [
            ("post", "/v1/evaluate", {"json": {"scene_id": "scenario-a", "formula": rng.choice(formulas)}}, {200}),
            ("post", "/v1/inference", {"json": {"scene_id": "scenario-a", "state": state}}, {200}),
            ("post", "/v1/validity", {"json": {"scene_id": "scenario-a", "state": state,
                                               "contacts": ["box-1", word]}}, {200}),
            ("post", "/v1/validity/batch", {"json": {"scene_id": "scenario-a", "checks": [
                {"state": state, "contacts": [word + "a"]}, {"state": state, "contacts": ["r1-side"]}]}}, {200}),
            ("post", "/v1/query", {"json": {"goal": f"atom_length({word}, N), X = '{word}b'"}}, {200}),
            ("get", "/health", {}, {200}),
            ("post", "/v1/evaluate", {"json": {"scene_id": "scenario-a", "formula": f"F {word}"}}, {422}),
            ("post", "/v1/evaluate", {"data": "{" * 40 + "}" * 40, "headers": {"Content-Type": "application/json"}}, {400, 422}),
            ("post", "/v1/inference", {"json": {"scene_id": f"no-such-{n}", "state": state}}, {404}),
        ]
        if n % 4 == 0:
            yield ("post", "/v1/evaluate", {"json": {"scene": new_scene(scene, "inline", n, names)}}, {200})
        if n % 8 == 0:
            new = new_scene(scene, "stored", n, names)
            yield ("put", f"/v1/scenes/{new['name']}", {"json": new, "headers": AUTH}, {201})
            yield ("delete", f"/v1/scenes/{new['name']}", {"headers": AUTH}, {204})


def new_scene(scene: dict, kind: str, n: int, names: int) -> dict:
    """Scene `scene` as a scene never seen before: named `kind-n`, or from a pool of `names`
    with the robot's start moved by n tenths of a millimetre."""
    if not names:
        return dict(scene, name=f"{kind}-{n}")
    x, y, yaw = scene["robot"]["start"]
    return dict(scene, name=f"{kind}-{n % names}",
                robot=dict(scene["robot"], start=[round(x + n * 1e-4, 4), y, yaw]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--warmup", type=int, default=8000)
    parser.add_argument("--requests", type=int, default=20_000)
    parser.add_argument("--every", type=int, default=1000, help="read the resident set every N requests")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--names", type=int, default=0, help="new scenes' names from a pool of N (0: new names)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    scene = read_yaml((ROOT / "scenes" / "scenario-a.yaml").read_text())
    readings = []
    with tempfile.TemporaryDirectory() as data_dir:
        proc, url = start_server(data_dir, 8)
        try:
            requests.put(f"{url}/v1/scenes/scenario-a", json=scene, headers=AUTH, timeout=60).raise_for_status()
            session = requests.Session()
            stream = requests_of(scene, random.Random(args.seed), args.names)
            for i in range(1, args.warmup + args.requests + 1):
                method, path, kwargs, expected = next(stream)
                answer = getattr(session, method)(f"{url}{path}", timeout=120, **kwargs)
                if answer.status_code not in expected:
                    raise RuntimeError(f"{method} {path}: {answer.status_code} {answer.text[:300]}")
                if i >= args.warmup and (i - args.warmup) % args.every == 0:
                    readings.append((i - args.warmup, rss_kb(proc.pid)))
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    growth_mb = (readings[-1][1] - readings[0][1]) / 1024
    result = {"warmup": args.warmup, "requests": args.requests, "names": args.names, "growth_mb": round(growth_mb, 2),
              "rss_mb": [[n, round(kb / 1024, 1)] for n, kb in readings], "load_average": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"resident set after {args.warmup} warm-up requests, every {args.every} requests (MB):")
        print("  " + ", ".join(f"{mb}" for _, mb in result["rss_mb"]))
        print(f"growth over {args.requests} requests: {result['growth_mb']} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
