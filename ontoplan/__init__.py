"""ontoplan: physics-based co-safe LTL motion planning with ontological knowledge."""

from kb.version import __version__  # noqa: F401  (the package's version, defined below every layer)
