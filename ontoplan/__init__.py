"""ontoplan: physics-based co-safe LTL motion planning with ontological knowledge."""

__version__ = "0.1.0"
