"""The plunit suites of the rule base, one pytest case per `.plt` file of prolog_rules/.

Each suite runs in its own `swipl` process through prolog_rules/run_tests.pl; plunit's report is
printed (`pytest -s` or a failure shows it whole) and its closing line is listed in the run's
"plunit" summary section (tests/conftest.py).
"""

import subprocess

import pytest

from conftest import PLUNIT_REPORTS
from kb.paths import PROLOG_RULES

SUITES = sorted(p.name for p in PROLOG_RULES.glob("*.plt"))


def test_every_rule_module_has_a_suite():
    modules = {p.stem for p in PROLOG_RULES.glob("*.pl")} - {"ontoplan", "run_tests"}
    assert modules <= {s.removesuffix(".plt") for s in SUITES}


@pytest.mark.parametrize("suite", SUITES)
def test_plunit_suite(suite, request):
    run = subprocess.run(["swipl", str(PROLOG_RULES / "run_tests.pl"), suite],
                         capture_output=True, text=True, timeout=60)
    report = run.stdout + run.stderr
    print(report)
    closing = [line.lstrip("% ") for line in report.splitlines() if " test" in line and ("passed" in line or "failed" in line)]
    request.config.stash.setdefault(PLUNIT_REPORTS, []).append((suite, closing[-1] if closing else "no result line"))
    assert run.returncode == 0, report
    assert "passed" in report and "failed" not in report.replace("0 tests failed", "")
