"""The plunit suites of the rule base, one pytest case per `.plt` file of prolog_rules/.

Each suite runs in its own `swipl` process through prolog_rules/run_tests.pl; plunit's report is
printed, so `pytest -s` (or a failure) shows it.
"""

import subprocess

import pytest

from kb.paths import PROLOG_RULES

SUITES = sorted(p.name for p in PROLOG_RULES.glob("*.plt"))


def test_every_rule_module_has_a_suite():
    modules = {p.stem for p in PROLOG_RULES.glob("*.pl")} - {"ontoplan", "run_tests"}
    assert modules <= {s.removesuffix(".plt") for s in SUITES}


@pytest.mark.parametrize("suite", SUITES)
def test_plunit_suite(suite):
    run = subprocess.run(["swipl", str(PROLOG_RULES / "run_tests.pl"), suite],
                         capture_output=True, text=True, timeout=60)
    report = run.stdout + run.stderr
    print(report)
    assert run.returncode == 0, report
    assert "passed" in report and "failed" not in report.replace("0 tests failed", "")
