"""What the bench scripts that measure checkouts by turns on clutter scenes share: their command
line (`--generate` cases, `--runs`, `--code` checkouts) and the cases and checkouts it names."""

from __future__ import annotations

import argparse
from pathlib import Path

from planner_backend.bench.scenegen import CLUTTER_FAMILIES, parse_generate


def checkout_parser(description: str, default: list[str]) -> argparse.ArgumentParser:
    """A parser with the shared options; `default` the `--generate` specs used without one."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generate", action="append", metavar="FAMILY=V@SIZE[,V@SIZE...]",
                        help="clutter scenes, as `ontoplan bench --generate` takes them; repeatable "
                             f"(default: {' and '.join(default)})")
    parser.add_argument("--runs", type=int, default=3, help="fresh processes per case and checkout (3)")
    parser.add_argument("--code", type=Path, action="append", default=[],
                        help="another checkout to measure by turns with this one")
    return parser


def cases_and_checkouts(parser, args, default: list[str], root: Path) -> tuple[list, list[Path]]:
    """The (family, variant, size) cases of `args` (or of `default`) and the checkouts: `root`
    first, then those of `--code`."""
    cases = [case for spec in (args.generate or default) for case in parse_generate(spec)]
    if any(family not in CLUTTER_FAMILIES for family, _, _ in cases):
        parser.error(f"--generate: the clutter families only ({', '.join(CLUTTER_FAMILIES)})")
    return cases, [root, *(c.resolve() for c in args.code)]
