"""Scenes uploaded as YAML (`application/yaml`), in-process: read as the command line reads a
scene file, the same scene as its JSON, and a bad one refused naming the line or the field."""

from __future__ import annotations

import yaml

from kb.paths import SCENES
from test_api import problem


def test_scenes_upload_as_yaml(client, auth, scene_doc):
    text = (SCENES / "scenario-a.yaml").read_text()
    created = client.post("/v1/scenes", data=text, content_type="application/yaml", headers=auth)
    assert created.status_code == 201 and created.get_json()["id"] == "scenario-a"
    again = client.post("/v1/scenes", json=scene_doc, headers=auth)  # the same scene as JSON
    assert again.status_code == 200 and again.get_json()["revision"] == 1
    edited = yaml.safe_dump(dict(scene_doc, formula="F p1"))
    replaced = client.put("/v1/scenes/scenario-a", data=edited, content_type="application/yaml", headers=auth)
    assert replaced.get_json()["revision"] == 2
    assert client.get("/v1/scenes/scenario-a").get_json()["formula"] == "F p1"


def test_bad_yaml_scenes_name_the_line_or_field_and_store_nothing(client, auth, scene_doc):
    broken = problem(client.post("/v1/scenes", data="name: [unclosed\n  x: 1\n",
                                 content_type="application/yaml", headers=auth), 422)
    assert broken["field"] == "line 2"
    bad = dict(scene_doc, name="bad-mass", bodies=[dict(b, mass=-1.0) if b["name"] == "box-1" else b
                                                   for b in scene_doc["bodies"]])
    index = [b["name"] for b in bad["bodies"]].index("box-1")
    refused = problem(client.post("/v1/scenes", data=yaml.safe_dump(bad), content_type="application/yaml",
                                  headers=auth), 422)
    assert refused["field"] == f"bodies[{index}].mass"
    assert problem(client.post("/v1/scenes", data="name: x", content_type="application/yaml"), 401)
    assert client.get("/v1/scenes").get_json() == {"scenes": []}


def test_the_openapi_document_offers_yaml(client):
    spec = client.get("/openapi.json").get_json()
    for method in ("post", "put"):
        path = "/v1/scenes" if method == "post" else "/v1/scenes/{scene_id}"
        assert "application/yaml" in spec["paths"][path][method]["requestBody"]["content"]
