"""The command line's shared behaviour: exit codes and the JSON error object (docs/CONTRACT.md, section 3)."""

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


def test_evaluate_tells_how_far_each_push_goes(capsys, tmp_path):
    """The text names each push's travel, and what blocks a push that has none."""
    import yaml

    scene = {"name": "flush", "workspace": [0, 0, 6, 4],
             "robot": {"model": "sphere", "radius": 0.2, "start": [1, 2, 0], "max_force": 10,
                       "max_speed": 1},
             "bodies": [{"name": "wall", "movable": False, "box": {"center": [3, 2], "size": [0.2, 4]}},
                        {"name": "crate", "movable": True, "mass": 1, "friction": 0.5,
                         "box": {"center": [2.7, 2], "size": [0.4, 1.2]}},
                        {"name": "safe", "movable": True, "mass": 100, "friction": 0.5,
                         "box": {"center": [1, 1], "size": [0.4, 0.4]}}],
             "regions": [{"name": "p1", "polygon": [[0.2, 3], [0.6, 3], [0.6, 3.6], [0.2, 3.6]]}]}
    path = tmp_path / "flush.yaml"
    path.write_text(yaml.safe_dump(scene))
    assert main(["evaluate", str(path), "--formula", "F p1"]) == 0
    out = capsys.readouterr().out
    travel = next(line for line in out.splitlines() if "travel" in line).split("travel", 1)[1]
    assert travel.strip() == ("+x blocked by wall, -x 2.50 m without an mRegion, "
                              "+y 1.40 m, -y 1.40 m")
    assert "safe   FixedBody (too heavy for this robot to push)" in out
