"""A real `ontoplan serve` process, spoken to over HTTP: every resource, the token, the OWL
round trip with a refused upload, persistence across a restart, plan jobs, the reasoning equal
to the in-process knowledge base field by field."""

import time

import pytest
import requests

from conftest import ServerProcess
from kb.scene import scene_from_dict

PROBLEM = "application/problem+json"


def problem(response, status):
    assert response.status_code == status, response.text
    assert response.headers["Content-Type"].startswith(PROBLEM)
    return response.json()


def job_when(job_url: str, done, what: str, polls: int = 600) -> dict:
    """The job of `job_url` once `done(job)` holds, asked every 0.3 s (the service has no event
    to wait on). The number of polls only keeps a broken service from hanging the test: what
    fails is that `what` never happened, not that it was slow."""
    for _ in range(polls):
        job = requests.get(job_url, timeout=10).json()
        if done(job):
            return job
        time.sleep(0.3)
    raise AssertionError(f"{what} never happened: {job}")


@pytest.fixture(scope="module")
def stored(server, scene_doc):
    r = requests.put(f"{server.url}/v1/scenes/scenario-a", json=scene_doc, headers=server.headers, timeout=30)
    assert r.status_code in (200, 201), r.text
    return "scenario-a"


def test_health_reports_versions(server):
    health = requests.get(f"{server.url}/health", timeout=5).json()
    assert health["status"] == "ok" and health["swi_prolog"].startswith("9.")
    assert health["ontology"] != "unknown" and health["writes_enabled"] is True


def test_reasoning_equals_the_in_process_knowledge_base(server, stored, scene_doc):
    from kb.local import LocalKnowledgeBase

    kb = LocalKnowledgeBase()
    sid = kb.load(scene_from_dict(scene_doc))
    state = {"robot": [1.5, 2.6, 0.0], "bodies": {"box-1": [1.5, 2.0, 0.0]}}
    previous = {"robot": [5.0, 5.0, 0.0]}
    cases = [
        ("/v1/evaluate", {"scene_id": stored}, kb.evaluate(sid)),
        ("/v1/evaluate", {"scene_id": stored, "formula": "F p1 | (F p2 & F p3)"}, kb.evaluate(sid, "F p1 | (F p2 & F p3)")),
        ("/v1/inference", {"scene_id": stored, "state": state, "previous": previous}, kb.inference(sid, state, previous)),
        ("/v1/validity", {"scene_id": stored, "state": state, "contacts": ["box-1"]}, kb.validity(sid, state, ["box-1"])),
        ("/v1/validity", {"scene_id": stored, "state": state, "contacts": ["r1-side", "nobody", "ünïcode 日本"]},
         kb.validity(sid, state, ["r1-side", "nobody", "ünïcode 日本"])),
        ("/v1/validity/batch", {"scene_id": stored, "checks": [{"state": state, "contacts": ["box-1"]},
                                                               {"state": previous, "contacts": ["r1-side"]}]},
         {"results": kb.validity_batch(sid, [(state, ["box-1"]), (previous, ["r1-side"])])}),
    ]
    for path, body, expected in cases:
        got = requests.post(f"{server.url}{path}", json=body, timeout=30).json()
        assert set(got) == set(expected), path
        for field in expected:
            assert got[field] == expected[field], (path, field)


def test_state_errors_name_the_field(server, stored):
    body = problem(requests.post(f"{server.url}/v1/inference", json={
        "scene_id": stored, "state": {"robot": [1, 1, 0], "bodies": {"no-such-box": [1, 1, 0]}}}, timeout=10), 422)
    assert body["field"] == "state.bodies"
    assert problem(requests.post(f"{server.url}/v1/evaluate", json={"scene_id": "missing"}, timeout=10), 404)["field"] == "scene_id"


def test_token_missing_and_wrong(server, scene_doc):
    url = f"{server.url}/v1/scenes"
    assert problem(requests.post(url, json=scene_doc, timeout=10), 401)["field"] == "Authorization"
    r = requests.delete(f"{url}/scenario-a", headers={"Authorization": "Bearer guess"}, timeout=10)
    assert problem(r, 401)["type"].endswith("token-wrong")
    assert requests.get(f"{url}/scenario-a", timeout=10).status_code == 200


def test_owl_round_trip_and_refused_uploads_keep_the_old_knowledge(server, stored, scene_doc):
    url = f"{server.url}/v1/scenes/{stored}/ontology"
    owl = requests.get(url, timeout=10)
    assert owl.headers["Content-Type"].startswith("application/rdf+xml") and "ontoplan.owl#Scene" in owl.text
    before = requests.get(f"{server.url}/v1/scenes/{stored}", timeout=10).json()
    rdf = {"Content-Type": "application/rdf+xml", **server.headers}
    broken = problem(requests.put(url, data=owl.text[: len(owl.text) // 2], headers=rdf, timeout=10), 422)
    assert broken["type"].endswith("bad-ontology") and broken.get("field")
    renamed = owl.text.replace(">scenario-a<", ">other-scene<")  # the scene inside is another one
    assert problem(requests.put(url, data=renamed, headers=rdf, timeout=10), 422)["field"] == "name"
    assert requests.get(f"{server.url}/v1/scenes/{stored}", timeout=10).json() == before
    assert requests.get(url, timeout=10).text == owl.text
    # an accepted edit: box-1 twice as heavy
    from kb.rdfxml_writer import scene_to_owl

    edited = dict(before, bodies=[dict(b, mass=2.0) if b["name"] == "box-1" else b for b in before["bodies"]])
    ok = requests.put(url, data=scene_to_owl(scene_from_dict(edited)), headers=rdf, timeout=30)
    assert ok.status_code == 200, ok.text
    after = requests.get(f"{server.url}/v1/scenes/{stored}", timeout=10).json()
    assert [b["mass"] for b in after["bodies"] if b["name"] == "box-1"] == [2.0]
    requests.put(f"{server.url}/v1/scenes/{stored}", json=scene_doc, headers=server.headers, timeout=30)


def test_query_over_http(server, stored):
    r = requests.post(f"{server.url}/v1/query", json={"goal": "body_kind(Scene, B, K)", "scene_id": stored}, timeout=10)
    kinds = {a["B"]: a["K"] for a in r.json()["answers"]}
    assert kinds["box-1"] == "movable" and kinds["r1-side"] == "fixed"
    for goal in ("shell('rm -rf ~')", "open('/etc/passwd', read, S)", "assert(x)"):
        assert problem(requests.post(f"{server.url}/v1/query", json={"goal": goal}, timeout=10), 403)
    # the time limit also holds in the server's worker threads, and the engine is free again after it
    slow = requests.post(f"{server.url}/v1/query", json={"goal": "repeat, fail", "time_limit": 0.5}, timeout=10)
    assert problem(slow, 403)["predicate"] == "repeat/0"
    slow = problem(requests.post(f"{server.url}/v1/query", json={"goal": "between(1, inf, X), X < 0",
                                                                 "time_limit": 0.5}, timeout=10), 422)
    assert slow["type"].endswith("query-time-limit") and slow["field"] == "time_limit"
    assert slow["detail"] == "the goal ran longer than 0.5 s and was stopped"
    assert requests.post(f"{server.url}/v1/evaluate", json={"scene_id": stored}, timeout=10).status_code == 200


def test_plan_job_cancelled_and_queue_bound(server):
    # A job that lasts: the simple planner (no knowledge) on a box flush against a wall across a
    # door searches for tens of seconds, where the knowledge-guided one may be done before its
    # first progress report.
    from planner_backend.bench.scenegen import family_scene

    doc = family_scene("flush", 1)
    requests.put(f"{server.url}/v1/scenes/{doc['name']}", json=doc, headers=server.headers,
                 timeout=30).raise_for_status()
    stored, url = doc["name"], f"{server.url}/v1/plans"
    assert problem(requests.post(url, json={"scene_id": stored}, timeout=10), 401)
    assert problem(requests.post(url, json={"scene_id": stored, "time_limit": -1}, headers=server.headers,
                                 timeout=10), 422)["field"] == "time_limit"
    ids = []
    for _ in range(5):  # one runs, four wait: the most the service takes
        r = requests.post(url, json={"scene_id": stored, "time_limit": 300, "seed": 1, "knowledge": False},
                          headers=server.headers, timeout=10)
        assert r.status_code == 202, r.text
        ids.append(r.json()["id"])
    assert problem(requests.post(url, json={"scene_id": stored}, headers=server.headers, timeout=10), 429)
    statuses = [requests.get(f"{url}/{i}", timeout=10).json()["status"] for i in ids]
    assert statuses == ["running", "queued", "queued", "queued", "queued"]
    # the running job reports live progress: how long it has planned, its tree, its lead (the
    # regions ahead, which end where F (p1 & F p2) accepts) and its distance to that
    progress = job_when(f"{url}/{ids[0]}", lambda job: job["progress"] is not None
                        or job["status"] != "running", "progress")["progress"]
    assert set(progress) == {"elapsed", "tree_size", "lead", "distance"}
    assert progress["elapsed"] > 0 and progress["tree_size"] >= 1 and progress["distance"] > 0
    regions = iter(progress["lead"])
    assert all(region in regions for region in ("p1", "p2")) and progress["lead"][-1] == "p2"
    for i in reversed(ids):
        assert requests.delete(f"{url}/{i}", headers=server.headers, timeout=10).status_code == 200
    jobs = [job_when(f"{url}/{i}", lambda job: job["status"] == "cancelled", f"job {i} cancelled") for i in ids]
    assert [j["status"] for j in jobs] == ["cancelled"] * 5
    assert problem(requests.get(f"{url}/{ids[0]}/picture", timeout=10), 409)["field"] == "id"  # the job is there, its picture is not


def test_huge_body_and_unknown_routes(server):
    big = requests.post(f"{server.url}/v1/evaluate", data=b"{" + b" " * (5 * 1024 * 1024) + b"}",
                        headers={"Content-Type": "application/json"}, timeout=30)
    assert problem(big, 413)["type"].endswith("body-too-large")
    assert problem(requests.get(f"{server.url}/v2/nothing", timeout=10), 404)
    wrong_method = requests.get(f"{server.url}/v1/evaluate", timeout=10)
    assert problem(wrong_method, 405) and "POST" in wrong_method.headers["Allow"]


def test_delete_a_scene(server, scene_doc):
    doc = dict(scene_doc, name="to-delete")
    assert requests.post(f"{server.url}/v1/scenes", json=doc, headers=server.headers, timeout=30).status_code == 201
    assert requests.delete(f"{server.url}/v1/scenes/to-delete", headers=server.headers, timeout=10).status_code == 204
    assert problem(requests.get(f"{server.url}/v1/scenes/to-delete", timeout=10), 404)["field"] == "scene_id"
    assert problem(requests.delete(f"{server.url}/v1/scenes/to-delete", headers=server.headers, timeout=10), 404)


def test_scenes_survive_a_restart(tmp_path, scene_doc):
    with ServerProcess(tmp_path) as first:
        r = requests.post(f"{first.url}/v1/scenes", json=scene_doc, headers=first.headers, timeout=30)
        assert r.status_code == 201
    with ServerProcess(tmp_path, token=None) as second:
        assert requests.get(f"{second.url}/v1/scenes", timeout=10).json()["scenes"][0]["id"] == "scenario-a"
        answer = requests.post(f"{second.url}/v1/evaluate", json={"scene_id": "scenario-a"}, timeout=30).json()
        assert answer["simplified"] == "F (p1 & F (p2 & F p4))"
        refused = problem(requests.delete(f"{second.url}/v1/scenes/scenario-a", timeout=10), 403)
        assert "ONTOPLAN_API_TOKEN" in refused["detail"]


@pytest.mark.slow
def test_plan_job_done_with_downloads(server):
    import yaml

    from kb.paths import SCENES

    doc = yaml.safe_load((SCENES / "car-ltl-demo.yaml").read_text())
    requests.put(f"{server.url}/v1/scenes/{doc['name']}", json=doc, headers=server.headers, timeout=30).raise_for_status()
    r = requests.post(f"{server.url}/v1/plans", json={"scene_id": doc["name"], "time_limit": 30, "seed": 1},
                      headers=server.headers, timeout=10)
    job_url = f"{server.url}/v1/plans/{r.json()['id']}"
    job = job_when(job_url, lambda job: job["status"] not in ("queued", "running"), "the job's end")
    assert job["status"] == "done" and job["plan"]["solved"] and job["plan"]["certified"]
    for kind, mimetype in (("picture", "image/png"), ("animation", "image/gif"), ("trajectory", "application/json")):
        assert job["plan"][kind] == f"/v1/plans/{job['id']}/{kind}"
        download = requests.get(f"{server.url}{job['plan'][kind]}", timeout=10)
        assert download.status_code == 200 and download.headers["Content-Type"].startswith(mimetype)


def test_plan_job_executes_in_sampled_worlds(server):
    """`robustness` and `worlds` on a plan job: the plan then carries what `ontoplan plan
    --robustness` and `ontoplan execute` report; bad values and a car scene are refused by name."""
    from test_push_system import push_scene

    doc = push_scene().to_dict()
    requests.put(f"{server.url}/v1/scenes/{doc['name']}", json=doc, headers=server.headers, timeout=30).raise_for_status()
    url = f"{server.url}/v1/plans"
    for body, field in (({"worlds": 0}, "worlds"), ({"robustness": 5000}, "robustness"),
                        ({"model_error": 2}, "model_error"), ({"pose_error": -0.1}, "pose_error")):
        refused = requests.post(url, json={"scene_id": doc["name"], **body}, headers=server.headers, timeout=10)
        assert problem(refused, 422)["field"] == field
    import yaml

    from kb.paths import SCENES

    car = yaml.safe_load((SCENES / "car-ltl-demo.yaml").read_text())
    requests.put(f"{server.url}/v1/scenes/{car['name']}", json=car, headers=server.headers, timeout=30).raise_for_status()
    refused = requests.post(url, json={"scene_id": car["name"], "worlds": 2}, headers=server.headers, timeout=10)
    assert problem(refused, 422)["field"] == "worlds"

    r = requests.post(url, json={"scene_id": doc["name"], "seed": 2, "time_limit": 30, "worlds": 2,
                                 "robustness": 3, "model_error": 0.1, "pose_error": 0.02},
                      headers=server.headers, timeout=10)
    assert r.status_code == 202, r.text
    job = job_when(f"{url}/{r.json()['id']}", lambda job: job["status"] not in ("queued", "running"),
                   "the job's end")
    assert job["status"] == "done", job
    plan = job["plan"]
    assert plan["solved"] and plan["robustness"]["worlds"] == 3
    execution = plan["execution"]
    assert execution["worlds"] == len(execution["records"]) == 2
    assert execution["succeeded"] == sum(r["succeeded"] for r in execution["records"])
    assert execution["model_error"] == {"mass": 0.1, "friction": 0.1, "pose": 0.02, "actuation": 0.1}
    assert job["progress"]["execution"]["world"] == 2  # the last report: the second world done
