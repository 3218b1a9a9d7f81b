"""A client generated from a running service's `/openapi.json` with openapi-python-client, made
and installed as api/README.md ("Using a generated client") tells a user to, into a temporary
directory: through it scenarios A and B are stored, evaluated (stored and sent along),
asked inference and validity, and a plan job on B is started and read back, every answer
equal to the in-process knowledge base's (kb.local.LocalKnowledgeBase). What the generator
leaves out of the client (bodies and answers that are not JSON) is pinned too, so that a change
of the document that makes it drop more fails here."""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ServerProcess
from kb.local import LocalKnowledgeBase
from kb.paths import SCENES
from kb.scene import scene_from_dict

BIN = Path(sys.executable).parent
PACKAGE = "ontoplan_knowledge_service_client"
#: What openapi-python-client cannot put in a client (only JSON bodies and JSON, text or
#: octet-stream answers are read): api/README.md says how a generated client does these.
LEFT_OUT = {"POST /v1/scenes", "PUT /v1/scenes/{scene_id}", "GET /v1/scenes/{scene_id}/ontology",
            "PUT /v1/scenes/{scene_id}/ontology", "GET /v1/plans/{job_id}/picture",
            "GET /v1/plans/{job_id}/animation"}


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    """A service of its own: the scenes are new to it, its plan queue is empty."""
    with ServerProcess(tmp_path_factory.mktemp("generated-client")) as proc:
        yield proc


def generate(url: str, work: Path) -> tuple[Path, str]:
    """The client's source tree from the document at `url`, as api/README.md makes it (the
    venv's bin on PATH, so that the generator's ruff formats it), and what the generator said."""
    env = {**os.environ, "PATH": os.pathsep.join([str(BIN), os.environ.get("PATH", "")])}
    done = subprocess.run([str(BIN / "openapi-python-client"), "generate", "--url", url, "--meta", "setup",
                           "--output-path", str(work / "source")],
                          capture_output=True, text=True, cwd=work, env=env, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return work / "source", done.stdout + done.stderr


@pytest.fixture(scope="module")
def generated(service, tmp_path_factory):
    """The generated client, pip-installed into a temporary directory (from this tree alone: no
    index, no build isolation, no dependencies, which the test extras installed) and imported
    from there; `left_out` the operations the generator reported it could not do in full."""
    work = tmp_path_factory.mktemp("client")
    source, said = generate(f"{service.url}/openapi.json", work)
    site = work / "site"
    installed = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-index", "--no-deps",
                                "--no-build-isolation", "--disable-pip-version-check", "--target", str(site),
                                str(source)], capture_output=True, text=True, timeout=300)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    sys.path.insert(0, str(site))
    try:
        client = importlib.import_module(PACKAGE)
        client.left_out = set(re.findall(r"WARNING parsing (\w+ \S+) within", said))
        yield client
    finally:
        sys.path.remove(str(site))
        for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
            del sys.modules[name]


def endpoint(resource: str, name: str):
    return importlib.import_module(f"{PACKAGE}.api.{resource}.{name}")


def as_json(value):
    """`value` as it travels in JSON (tuples as lists)."""
    return json.loads(json.dumps(value))


def test_only_bodies_and_answers_that_are_not_json_are_left_out(generated):
    assert generated.left_out == LEFT_OUT


def test_a_generated_client_stores_evaluates_infers_and_plans(service, generated):
    models = importlib.import_module(f"{PACKAGE}.models")
    client = generated.AuthenticatedClient(base_url=service.url, token=service.token,
                                           raise_on_unexpected_status=True, timeout=60)
    local = LocalKnowledgeBase()
    docs = {name: yaml.safe_load((SCENES / f"{name}.yaml").read_text()) for name in ("scenario-a", "scenario-b")}
    ids = {}
    for name, doc in docs.items():
        scene = models.Scene.from_dict(doc)
        assert scene.to_dict() == doc  # every body with all its fields: a movable one keeps its mass
        created = endpoint("scenes", "post_v1_scenes").sync_detailed(client=client, body=scene)
        assert created.status_code == 201 and created.parsed.id == name, created.content
        stored = endpoint("scenes", "get_v1_scenes_scene_id").sync(scene_id=name, client=client)
        assert isinstance(stored, models.Scene)
        assert stored.to_dict() == as_json(scene_from_dict(doc).to_dict())
        ids[name] = local.load(scene_from_dict(doc))

    # a plan job on B, started first: it plans while the knowledge is asked
    plan_request = models.PlanRequest(scene_id="scenario-b", seed=3, time_limit=60.0)
    started = endpoint("plans", "post_v1_plans").sync_detailed(client=client, body=plan_request)
    assert started.status_code == 202 and isinstance(started.parsed, models.PlanCreated), started.content
    job_id = started.parsed.id
    refused = endpoint("plans", "post_v1_plans").sync_detailed(client=client, body=models.PlanRequest(scene_id="none"))
    assert refused.status_code == 404 and isinstance(refused.parsed, models.Problem)
    assert refused.parsed.field == "scene_id"
    job = endpoint("plans", "get_v1_plans_job_id").sync(job_id=job_id, client=client)
    assert job.id == job_id and job.status.value in ("queued", "running", "done")
    assert job.request.to_dict() == plan_request.to_dict()
    failed = models.PlanJob.from_dict({**job.to_dict(), "status": "failed", "error": refused.parsed.to_dict()})
    assert isinstance(failed.error, models.Problem)  # a failed job's problem is read as one

    evaluate = endpoint("reasoning", "post_v1_evaluate").sync
    for name, doc in docs.items():
        sid = ids[name]
        answer = evaluate(client=client, body=models.EvaluateStoredScene(scene_id=name))
        assert isinstance(answer, models.EvaluateAnswer)
        expected = as_json(local.evaluate(sid))
        assert answer.to_dict() == expected
        assert answer.simplified == expected["simplified"]
        for body, knowledge in answer.bodies.additional_properties.items():
            assert isinstance(knowledge, models.BodyKnowledge) and knowledge.class_ == expected["bodies"][body]["class"]
        formula = "F p1 | (F p2 & F p4)"
        sent = evaluate(client=client, body=models.EvaluateSentScene(scene=models.Scene.from_dict(doc), formula=formula))
        assert sent.to_dict() == as_json(local.evaluate(sid, formula))
    untasked = {field: value for field, value in docs["scenario-a"].items() if field != "formula"}
    answer = evaluate(client=client, body=models.EvaluateSentScene(scene=models.Scene.from_dict(untasked)))
    assert answer.formula is None  # no task: no formula, and no simplified one
    assert answer.to_dict() == as_json(local.evaluate(local.load(scene_from_dict(untasked))))

    inference = endpoint("reasoning", "post_v1_inference").sync
    validity = endpoint("reasoning", "post_v1_validity").sync
    cases = [  # A: the robot at box-1 in its channel, then at a wall too; B: box-1 pushed under box-2
        ("scenario-a", {"robot": [1.5, 2.6, 0.0], "bodies": {"box-1": [1.5, 2.0, 0.0]}}, ["box-1"]),
        ("scenario-a", {"robot": [1.5, 2.6, 0.0]}, ["r1-channel-left", "box-1"]),
        ("scenario-b", {"robot": [4.4, 4.0, 0.0], "bodies": {"box-1": [5.0, 4.0, 0.0]}}, ["box-1"]),
    ]
    changes = []
    for name, state, contacts in cases:
        sid, start = ids[name], {"robot": docs[name]["robot"]["start"]}
        kappa = inference(client=client, body=models.InferenceRequest(
            scene_id=name, state=models.State.from_dict(state), previous=models.State.from_dict(start)))
        assert isinstance(kappa, models.InferenceAnswer)
        expected = as_json(local.inference(sid, state, start))
        assert kappa.to_dict() == expected
        assert [change.from_ for change in kappa.changes] == [change["from"] for change in expected["changes"]]
        changes += expected["changes"]
        valid = validity(client=client, body=models.ValidityRequest(
            scene_id=name, state=models.State.from_dict(state), contacts=contacts))
        assert isinstance(valid, models.ValidityAnswer)
        assert valid.to_dict() == as_json(local.validity(sid, state, contacts))
    assert any(change["from"] != change["to"] for change in changes)  # a class changed on the way

    deadline = time.monotonic() + 180  # keeps a broken job from hanging the test; B plans in seconds
    while job.status.value in ("queued", "running") and time.monotonic() < deadline:
        time.sleep(0.3)
        job = endpoint("plans", "get_v1_plans_job_id").sync(job_id=job_id, client=client)
    assert job.status.value == "done", job.to_dict()
    plan = job.plan.to_dict()
    evaluation = local.evaluate(ids["scenario-b"])
    assert (plan["formula"], plan["simplified"]) == (evaluation["formula"], evaluation["simplified"])
    assert plan["solved"] and plan["certified"], plan
    trajectory = endpoint("plans", "get_v1_plans_job_id_trajectory").sync(job_id=job_id, client=client)
    assert isinstance(trajectory, models.Trajectory)
    assert (trajectory.formula, trajectory.simplified) == (plan["formula"], plan["simplified"])
    states = len(trajectory.robot)
    assert len(trajectory.pushing) == states and sum(trajectory.steps) == states - 1
    assert {body: len(poses) for body, poses in trajectory.bodies.additional_properties.items()} == {
        "box-1": states, "box-2": states}
    # what the generator leaves out, through the httpx client it carries (api/README.md)
    http = client.get_httpx_client()
    picture = http.get(plan["picture"])
    assert picture.status_code == 200 and picture.content.startswith(b"\x89PNG")
    owl = http.get("/v1/scenes/scenario-a/ontology")
    assert owl.status_code == 200 and "ontoplan.owl#Scene" in owl.text
    replaced = http.put("/v1/scenes/scenario-a/ontology", content=owl.content,
                        headers={"Content-Type": "application/rdf+xml"})
    assert replaced.status_code == 200 and replaced.json()["id"] == "scenario-a", replaced.text
    again = evaluate(client=client, body=models.EvaluateStoredScene(scene_id="scenario-a"))
    assert again.to_dict() == as_json(local.evaluate(ids["scenario-a"]))
