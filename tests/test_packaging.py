"""A non-editable install runs: the wheel carries the rule base, the ontology, the rules of
/v1/query and every file of the web page, which live beside the packages (kb/paths.py) or are
not Python."""

import json
import os
import shutil
import subprocess
import sys
import zipfile

from api.page import STATIC
from kb.paths import ROOT, SCENES


def test_wheel_carries_the_rules_and_an_install_of_it_evaluates(tmp_path):
    # built from a copy of the sources: setuptools builds in the source tree, whose `build/`
    # of an earlier build would go into the wheel too
    source = tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".*", "out", "build", "*.egg-info", "__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path / "dist"),
                    str(source)], check=True, capture_output=True)
    (wheel,) = (tmp_path / "dist").glob("ontoplan-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for rules in (ROOT / "prolog_rules").glob("*.pl"):
        assert f"prolog_rules/{rules.name}" in names
    assert {"ontologies/ontoplan.owl", "ontologies/ontoplan-dul.owl", "api/query.pl", "api/query_lang.pl"} <= names
    assert {f"api/static/{p.relative_to(STATIC)}" for p in STATIC.rglob("*") if p.is_file()} <= names

    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target),
                    str(wheel)], check=True, capture_output=True)
    program = ("import json, sys, kb.paths, ontoplan.cli; assert kb.paths.__file__.startswith(sys.argv[1]), kb.paths.__file__; "
               "sys.exit(ontoplan.cli.main(['evaluate', sys.argv[2], '--json']))")
    run = subprocess.run([sys.executable, "-c", program, str(target), str(SCENES / "scenario-a.yaml")],
                         cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(target)),
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["simplified"] == "F (p1 & F (p2 & F p4))"
