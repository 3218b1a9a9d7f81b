"""The project's version, in its lowest layer so that every package may name it (the command
line, the service's /health and OpenAPI document, the benchmark logs); pyproject.toml reads it
from here."""

__version__ = "0.1.0"
