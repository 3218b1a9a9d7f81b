"""The scene schema: both paper scenes load, and every kind of bad field is named."""

import copy
import json

import pytest
import yaml

from kb.errors import SceneError
from kb.scene import scene_from_dict
from kb.scene_files import load_scene, parse_scene_text


def scene_doc(**changes):
    """A tiny valid scene document; `changes` replace top-level fields."""
    doc = {
        "name": "tiny",
        "workspace": [0, 0, 4, 4],
        "robot": {"model": "sphere", "radius": 0.2, "mass": 1.0, "start": [0.5, 0.5, 0.0],
                  "max_force": 10.0, "max_speed": 1.0},
        "bodies": [
            {"name": "wall-1", "movable": False, "box": {"center": [2, 1], "size": [0.2, 2], "height": 0.5}},
            {"name": "box-1", "movable": True, "box": {"center": [3, 3], "size": [0.4, 0.4], "height": 0.3},
             "mass": 1.0, "friction": 0.5},
        ],
        "regions": [{"name": "p1", "polygon": [[3.5, 3.5], [3.9, 3.5], [3.9, 3.9], [3.5, 3.9]]}],
    }
    doc.update(changes)
    return doc


def test_paper_scenes_load():
    a = load_scene("scenes/scenario-a.yaml")
    b = load_scene("scenes/scenario-b.yaml")
    assert a.proposition_names == ("p1", "p2", "p3", "p4")
    assert [x.name for x in a.movable_bodies] == ["box-1", "box-2", "box-3"]
    assert a.formula == "F (p1 & F (p2 & F (p3 | p4)))"
    assert b.formula == "F (p1 & F (p3 & F (p2 & F p4)))"


def test_to_dict_round_trips():
    s = scene_from_dict(scene_doc())
    assert scene_from_dict(json.loads(json.dumps(s.to_dict()))) == s
    a = load_scene("scenes/scenario-a.yaml")
    assert parse_scene_text(yaml.safe_dump(a.to_dict())) == a


def test_defaults_and_orientation():
    doc = scene_doc()
    doc["regions"][0]["polygon"].reverse()  # clockwise: stored counter-clockwise
    s = scene_from_dict(doc)
    assert s.body("box-1").push_axes == ("x", "y")
    assert s.region("p1").shape.exterior.is_ccw


def _broken(path, value):
    doc = scene_doc()
    target = doc
    *parents, last = path
    for key in parents:
        target = target[key]
    if value is KeyError:
        del target[last]
    else:
        target[last] = value
    return doc


@pytest.mark.parametrize("path, value, where", [
    (["name"], "Bad Name", "name"),
    (["workspace"], [0, 0, 4], "workspace"),
    (["workspace"], [4, 0, 0, 4], "workspace"),
    (["robot", "model"], "tank", "robot.model"),
    (["robot", "radius"], "wide", "robot.radius"),
    (["robot", "start"], KeyError, "robot.start"),
    (["bodies", 1, "mass"], -1, "bodies[1].mass"),
    (["bodies", 1, "push_axes"], ["z"], "bodies[1].push_axes"),
    (["bodies", 0, "mass"], 3.0, "bodies[0].mass"),
    (["bodies", 1, "box", "size"], [0.4], "bodies[1].box.size"),
    (["bodies", 1, "name"], "wall-1", "bodies[1].name"),
    (["regions", 0, "name"], "true", "regions[0].name"),
    (["regions", 0, "name"], "F", "regions[0].name"),
    (["regions", 0, "polygon"], [[0, 0], [1, 1]], "regions[0].polygon"),
    (["regions", 0, "polygon"], [[0, 0], [1, 1], [1, 0], [0, 1]], "regions[0].polygon"),
    (["formula"], 7, "formula"),
    (["colour"], "red", "colour"),
])
def test_bad_fields_are_named(path, value, where):
    with pytest.raises(SceneError) as err:
        scene_from_dict(_broken(path, value))
    assert err.value.where == where
    assert where in str(err.value)


def test_overlapping_regions_refused():
    doc = scene_doc()
    doc["regions"].append({"name": "p2", "polygon": [[3.7, 3.7], [4, 3.7], [4, 4], [3.7, 4]]})
    with pytest.raises(SceneError, match="overlaps region 'p1'") as err:
        scene_from_dict(doc)
    assert err.value.where == "regions[1].polygon"


def test_car_scene_has_fixed_bodies_only():
    doc = scene_doc()
    doc["robot"] = {"model": "car", "radius": 0, "start": [0.5, 0.5, 0], "max_speed": 1.0}
    with pytest.raises(SceneError) as err:
        scene_from_dict(doc)
    assert err.value.where == "bodies[1].movable"
    del doc["bodies"][1]
    assert scene_from_dict(doc).robot.model == "car"


def test_unreadable_text_names_the_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nworkspace: [0, 0\n")
    with pytest.raises(SceneError, match="line"):
        load_scene(bad)
    with pytest.raises(SceneError, match="no such file"):
        load_scene(tmp_path / "missing.yaml")


def test_scenes_are_immutable():
    s = scene_from_dict(scene_doc())
    with pytest.raises(Exception):
        s.name = "other"
    doc = scene_doc()
    before = copy.deepcopy(doc)
    scene_from_dict(doc)
    assert doc == before
