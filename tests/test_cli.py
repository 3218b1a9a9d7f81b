"""The command line's shared behaviour: exit codes and the JSON error object (contract section 3)."""

import json

from ontoplan.cli import main


def test_usage_errors_exit_3_not_2(capsys):
    assert main(["evaluate"]) == 3  # missing SCENE: argparse would exit 2, which means "infeasible"
    assert main(["no-such-command"]) == 3
    assert "usage" in capsys.readouterr().err


def test_bad_input_with_json_prints_one_error_object(capsys, tmp_path):
    assert main(["evaluate", str(tmp_path / "missing.yaml"), "--json"]) == 3
    out, err = capsys.readouterr()
    error = json.loads(out)["error"]
    assert error["type"] == "bad-scene" and error["where"].endswith("missing.yaml")
    assert "no such file" in err


def test_infeasible_formula_exits_2(capsys):
    assert main(["evaluate", "scenes/scenario-a.yaml", "--formula", "F p3 & F p1", "--json"]) == 2
    answer = json.loads(capsys.readouterr().out)
    assert answer["feasible"] is False and answer["simplified"] is None
