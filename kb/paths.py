"""Where the project's data lives: the ontologies and the Prolog rules beside the packages."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ONTOLOGIES = ROOT / "ontologies"
PROLOG_RULES = ROOT / "prolog_rules"
SCENES = ROOT / "scenes"
