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
