"""One module per `ontoplan` sub-command; each defines `register(subparsers)`.

A command's handler takes the parsed arguments and returns `(result, exit_code)`, where `result`
is the JSON object of the contract; `render(result)` (optional, same module) gives the
human-readable text printed without `--json`. Errors are raised as `kb.errors.OntoplanError`.
"""

#: The sub-command modules, in the order `ontoplan --help` lists them.
MODULES = (
    "evaluate",
    "plan",
    "execute",
    "automaton",
    "check_trace",
    "formulate",
    "serve",
    "bench",
)


def check_out_dir(path, option: str, files=()) -> None:
    """Refuse (BadInput naming `option`) an output directory that cannot be made: a file is in
    its place, or the nearest folder that exists above it is not a writable directory, or one of
    the `files` to be written in it is there as something else than a file (a directory, a FIFO,
    or a symbolic link, through which the file would be written elsewhere). Checked before the
    work whose results go there, and without creating anything."""
    import os
    from pathlib import Path

    from kb.errors import BadInput

    path = Path(path)
    for name in files:
        target = path / name
        if target.is_symlink() or (target.exists() and not target.is_file()):
            raise BadInput(f"cannot write {name} in the output directory {str(path)!r}: it is "
                           f"there and not a file{' (a symbolic link)' * target.is_symlink()}", option)
    for place in (path, *path.absolute().parents):
        if place.exists():
            if not place.is_dir():
                raise BadInput(f"cannot make the output directory {str(path)!r}: {str(place)!r} "
                               "is not a directory", option)
            if place != path and not os.access(place, os.W_OK | os.X_OK):
                raise BadInput(f"cannot make the output directory {str(path)!r}: {str(place)!r} "
                               "is not writable", option)
            return
