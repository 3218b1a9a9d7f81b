"""The `ontoplan` command line (docs/CONTRACT.md, section 3): exit codes, --json, errors on stderr."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys

from kb.errors import OntoplanError
from kb.version import __version__
from ontoplan.commands import MODULES


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ontoplan",
        description="Physics-based co-safe LTL motion planning with ontological knowledge.",
        epilog="Exit codes: 0 success, 1 no plan within the time limit, 2 formula infeasible for "
               "the scene, 3 bad input, 4 knowledge service unreachable.")
    parser.add_argument("--version", action="version", version=f"ontoplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in MODULES:
        try:
            module = importlib.import_module(f"ontoplan.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"ontoplan.commands.{name}":
                continue  # a command not written yet
            raise
        cmd = module.register(sub)
        cmd.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        cmd.set_defaults(render=getattr(module, "render", None))
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else argv
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage; 2 means "infeasible" here, so: 3
        return 0 if exc.code in (0, None) else 3
    want_json = getattr(args, "json", False)
    try:
        result, code = args.run(args)
    except OntoplanError as exc:
        print(f"ontoplan {args.command}: {exc}", file=sys.stderr)
        if want_json:
            print(json.dumps({"error": exc.to_dict()}))
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    try:
        if want_json or args.render is None:
            print(json.dumps(result, indent=None if want_json else 2))
        else:
            print(args.render(result))
        sys.stdout.flush()
    except BrokenPipeError:  # the reader stopped reading (`| head`): the outcome is the same
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the flush at exit finds somewhere to go
    return code


if __name__ == "__main__":
    sys.exit(main())
