"""The knowledge service in-process (flaskr-style `client`): errors as problem+json with the
field at fault, the token, the OpenAPI document, the query sandbox."""

import pytest

PROBLEM = "application/problem+json"


def problem(response, status):
    assert response.status_code == status, response.get_data(as_text=True)
    assert response.mimetype == PROBLEM
    body = response.get_json(force=True)
    assert {"type", "title", "status", "detail"} <= set(body) and body["status"] == status
    return body


def test_openapi_document_lists_every_resource(client):
    spec = client.get("/openapi.json").get_json()
    assert spec["openapi"].startswith("3.")
    for path in ("/health", "/v1/scenes", "/v1/scenes/{scene_id}/ontology", "/v1/evaluate",
                 "/v1/inference", "/v1/validity", "/v1/query", "/v1/plans", "/v1/plans/{job_id}", "/v1/constants"):
        assert path in spec["paths"]
    post = spec["paths"]["/v1/scenes"]["post"]
    assert {"application/json", "application/rdf+xml"} <= set(post["requestBody"]["content"])
    assert post["security"] == [{"bearerAuth": []}]
    schemas = spec["components"]["schemas"]
    assert schemas["EvaluateStoredScene"]["additionalProperties"] is schemas["EvaluateSentScene"]["additionalProperties"] is False


def test_the_rule_base_constants_are_served(client):
    """What a planner on another machine computes with (kb/planar.py): the rules' own numbers."""
    from kb.engine import Var, get_engine

    answer = client.get("/v1/constants")
    assert answer.status_code == 200
    (slop,) = get_engine().once("rectangles", "contact_slop", Var())
    (radii,) = get_engine().once("mregions", "mregion_depth_radii", Var())
    assert answer.get_json() == {"contact_slop": slop, "contact_wedge": 2 * slop, "mregion_depth_radii": radii}


@pytest.mark.parametrize("method, path, status", [
    ("get", "/nowhere", 404), ("delete", "/v1/evaluate", 405), ("put", "/health", 405),
    ("get", "/v1/plans/nosuchjob", 404), ("get", "/v1/scenes/no-such-scene", 404)])
def test_unknown_routes_and_methods_are_problems(client, method, path, status):
    problem(getattr(client, method)(path), status)


def test_bad_json_and_wrong_media_type(client):
    assert problem(client.post("/v1/evaluate", data="{not json", content_type="application/json"), 400)["field"] == "body"
    assert problem(client.post("/v1/evaluate", data="x", content_type="text/plain"), 415)["field"] == "Content-Type"


def test_body_too_large_is_413(client):
    big = b"[" + b"0," * (3 * 1024 * 1024) + b"0]"
    problem(client.post("/v1/evaluate", data=big, content_type="application/json"), 413)


@pytest.mark.parametrize("robot, field", [
    ([1, True, 0], "state.robot[1]"), ([1, 2, 1e400], "state.robot[2]"), (["1", 2, 0], "state.robot[0]"),
    ([1, 2], "state.robot"), ({"x": 1}, "state.robot")])
def test_poses_must_be_three_finite_numbers(client, robot, field):
    body = {"scene_id": "a", "checks": [{"state": {"robot": robot}, "contacts": []}]}
    assert problem(client.post("/v1/validity/batch", json=body), 422)["field"] == f"checks[0].{field}"


def test_request_fields_are_named(client):
    body = problem(client.post("/v1/inference", json={"scene_id": "a", "state": {"robot": [1, "x", 0]}}), 422)
    assert body["field"] == "state.robot[1]"
    body = problem(client.post("/v1/evaluate", json={"scene_id": "a", "bogus": 1}), 422)
    assert body["field"] == "bogus"
    body = problem(client.post("/v1/evaluate", json={}), 422)
    assert body["field"] == "scene_id"


def test_writes_need_the_token(client, scene_doc, auth):
    assert problem(client.post("/v1/scenes", json=scene_doc), 401)["field"] == "Authorization"
    assert problem(client.post("/v1/scenes", data="x", content_type="text/plain"), 401)  # the token first
    wrong = {"Authorization": "Bearer not-the-token"}
    assert problem(client.post("/v1/scenes", json=scene_doc, headers=wrong), 401)["type"].endswith("token-wrong")
    assert client.get("/v1/scenes").get_json() == {"scenes": []}
    assert client.post("/v1/scenes", json=scene_doc, headers=auth).status_code == 201


def test_without_a_configured_token_writes_are_refused(tmp_path, scene_doc):
    from api.app import create_app

    client = create_app({"DATA_DIR": str(tmp_path), "API_TOKEN": None}).test_client()
    body = problem(client.post("/v1/scenes", json=scene_doc, headers={"Authorization": "Bearer x"}), 403)
    assert "ONTOPLAN_API_TOKEN" in body["detail"] and "--token-file" in body["detail"]
    assert client.get("/health").get_json()["writes_enabled"] is False


def test_bad_scene_names_the_field_and_stores_nothing(client, scene_doc, auth):
    import copy

    doc = copy.deepcopy(scene_doc)
    doc["bodies"][13]["mass"] = "heavy"
    assert problem(client.post("/v1/scenes", json=doc, headers=auth), 422)["field"] == "bodies[13].mass"
    doc = copy.deepcopy(scene_doc)
    doc["regions"][1]["polygon"] = doc["regions"][0]["polygon"]  # overlapping regions: kb.scene's check
    assert problem(client.post("/v1/scenes", json=doc, headers=auth), 422)["field"] == "regions[1].polygon"
    assert client.get("/v1/scenes").get_json() == {"scenes": []}


def test_scene_conflict_and_idempotent_create(client, scene_doc, auth):
    import copy

    assert client.post("/v1/scenes", json=scene_doc, headers=auth).get_json() == {"id": "scenario-a", "revision": 1}
    again = client.post("/v1/scenes", json=scene_doc, headers=auth)
    assert again.status_code == 200 and again.get_json()["revision"] == 1
    other = copy.deepcopy(scene_doc)
    other["robot"]["max_speed"] = 2.0
    assert problem(client.post("/v1/scenes", json=other, headers=auth), 409)["field"] == "name"
    replaced = client.put("/v1/scenes/scenario-a", json=other, headers=auth)
    assert replaced.get_json()["revision"] == 2
    assert client.get("/v1/scenes/scenario-a").get_json()["robot"]["max_speed"] == 2.0
    assert problem(client.put("/v1/scenes/other-name", json=other, headers=auth), 422)["field"] == "name"


def test_evaluate_an_inline_scene_and_a_bad_formula(client, scene_doc):
    answer = client.post("/v1/evaluate", json={"scene": scene_doc}).get_json()
    assert answer["simplified"] == "F (p1 & F (p2 & F p4))"
    assert [n["proposition"] for n in answer["nonvalid"]] == ["p3"]
    body = problem(client.post("/v1/evaluate", json={"scene": scene_doc, "formula": "F (p1 &"}), 422)
    assert body["type"].endswith("bad-formula") and isinstance(body["position"], int)
    infeasible = client.post("/v1/evaluate", json={"scene": scene_doc, "formula": "F p3 & F p1"}).get_json()
    assert infeasible["feasible"] is False and infeasible["simplified"] is None


@pytest.mark.parametrize("goal, culprit", [
    ("shell('touch pwned')", "shell/1"), ("open('x.txt', write, S)", "open/3"),
    ("assert(owned)", "assert/1"), ("member(G, [shell(ls)]), call(G)", "G"),
    ("system:halt", "system:halt"), ("call(shell, ls)", "call/2"),
    ("findall(X, retract(X), L)", "retract/1")])
def test_queries_with_side_effects_are_refused(client, goal, culprit):
    body = problem(client.post("/v1/query", json={"goal": goal}), 403)
    assert body["predicate"] == culprit and body["field"] == "goal"


def test_a_query_naming_a_scene_reads_its_triples(client, scene_doc, auth):
    """The rules take a scene's facts without its triples; a query that names the scene finds
    them in the store, the same numbers as the rules' facts."""
    bodies = [dict(b, name="crate-q") if b["name"] == "box-1" else b for b in scene_doc["bodies"]]
    client.post("/v1/scenes", json=dict(scene_doc, name="triples-q", bodies=bodies), headers=auth)
    mass = "http://www.ontoplan.org/ontology/ontoplan.owl#mass"
    goal = f"rdf(I, '{mass}', literal(type(_, M))), sub_atom(I, _, _, 0, '#crate-q')"
    assert client.post("/v1/evaluate", json={"scene_id": "triples-q"}).status_code == 200  # loaded
    assert client.post("/v1/query", json={"goal": goal}).get_json()["answers"] == []  # no triples yet
    answer = client.post("/v1/query", json={"goal": goal, "scene_id": "triples-q"}).get_json()
    (found,) = answer["answers"]
    assert found["I"].startswith("http://www.ontoplan.org/scenes/loaded/") and float(found["M"]) == 1.0
    facts = client.post("/v1/query", json={"goal": "body_mass(Scene, 'crate-q', M)", "scene_id": "triples-q"})
    assert [a["M"] for a in facts.get_json()["answers"]] == [1.0]


def test_query_answers_syntax_errors_and_time_limit(client, scene_doc, auth):
    client.post("/v1/scenes", json=scene_doc, headers=auth)
    answer = client.post("/v1/query", json={"goal": "body(Scene, B, movable)", "scene_id": "scenario-a"}).get_json()
    assert [a["B"] for a in answer["answers"]] == ["box-1", "box-2", "box-3"] and answer["more"] is False
    assert client.post("/v1/query", json={"goal": "between(1, 10, X)", "limit": 3}).get_json() == {
        "answers": [{"X": 1}, {"X": 2}, {"X": 3}], "more": True}
    body = problem(client.post("/v1/query", json={"goal": "member(X, [a"}), 422)
    assert body["field"] == "goal" and body["position"] >= 0
    body = problem(client.post("/v1/query", json={"goal": "between(1, inf, X), X < 0", "time_limit": 0.3}), 422)
    assert body["type"].endswith("query-time-limit")
    names = {p["name"] for p in client.get("/v1/query/predicates").get_json()["predicates"]}
    assert {"body", "body_kind", "nonvalid", "kappa", "rdf_has"} <= names


@pytest.mark.parametrize("suite", ["query.plt", "query_lang.plt"])
def test_query_plunit_suite(suite):
    """api/query.plt and api/query_lang.plt, the Prolog side of the query endpoint (the sandbox,
    KnowRob's terms), each in its own swipl."""
    import subprocess
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "api" / suite
    done = subprocess.run(["swipl", "-g", "run_tests, halt(0)", "-t", "halt(1)", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_non_ascii_answers_come_back_whole(client):
    answer = client.post("/v1/query", json={"goal": "atom_codes(A, [233, 26085, 128512]), atom_length(A, N)"}).get_json()
    assert answer["answers"] == [{"A": "é日😀", "N": 3}]
    answer = client.post("/v1/query", json={"goal": "atom_length('日本', N), X = \"é\""}).get_json()
    assert answer["answers"] == [{"N": 2, "X": "é"}]


def test_finished_jobs_are_forgotten_oldest_first(tmp_path, monkeypatch, scene_doc):
    """Jobs are kept in memory: a bounded number of finished ones (no process is started here:
    every job is cancelled while it waits)."""
    import api.jobs
    from kb.scene import scene_from_dict

    monkeypatch.setattr(api.jobs, "KEEP_FINISHED", 3)
    jobs = api.jobs.PlanJobs(None, tmp_path, workers=0, queue=100)
    ids = []
    for _ in range(6):
        job = jobs.submit(scene_from_dict(scene_doc), {"scene_id": "scenario-a"})
        assert jobs.cancel(job.id).status == "cancelled"
        ids.append(job.id)
    assert [i in jobs._jobs for i in ids] == [False, False, False, True, True, True]


# --- the one-pass readers of states and checks (api/schemas.py, Quick) --------------------------

from hypothesis import given, settings, strategies as st  # noqa: E402

import marshmallow as ma  # noqa: E402

from api.schemas import StateSchema, ValidityCheck, loaded_state, quick_check  # noqa: E402
from kb.errors import BadInput  # noqa: E402
from kb.state import read_state  # noqa: E402

_numbers = st.one_of(st.floats(), st.integers(min_value=-10**400, max_value=10**400), st.booleans(),
                     st.text(max_size=2), st.none())
_poses = st.one_of(st.lists(_numbers, min_size=2, max_size=4),
                   st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=3, max_size=3),
                   st.lists(st.one_of(st.floats(), st.integers(), st.booleans()), min_size=3, max_size=3),
                   st.dictionaries(st.text(max_size=2), _numbers, max_size=2), _numbers)
_states = st.one_of(
    st.fixed_dictionaries({"robot": _poses}, optional={"bodies": st.one_of(
        st.dictionaries(st.text(max_size=4), _poses, max_size=3), _numbers)}),
    st.dictionaries(st.sampled_from(["robot", "bodies", "yaw"]), _poses, max_size=3), _numbers)
_checks = st.one_of(
    st.fixed_dictionaries({"state": _states, "contacts": st.one_of(
        st.lists(st.one_of(st.text(max_size=4), _numbers), max_size=3), _numbers)}),
    st.dictionaries(st.sampled_from(["state", "contacts", "robot"]), _states, max_size=3))


def _agree(quick, schema, value):
    """`quick` reads `value` exactly as the schema loads it, or leaves it to the schema."""
    found = quick(value)
    try:
        loaded = schema.load(value)
    except ma.ValidationError:
        assert found is None, value
        return
    if found is not None:
        assert found == loaded and all(type(v) is float for v in found.get("robot", [])), value


def _loaded_or_none(load, value):
    try:
        return load(value)
    except ma.ValidationError:
        return None


@settings(max_examples=400, deadline=None)
@given(_states)
def test_the_state_checker_takes_exactly_what_the_published_schema_says(value):
    """kb.state.read_state, the one checker of a state, and StateSchema, what /openapi.json
    publishes of a state: the same states accepted, read as the same numbers."""
    documented = _loaded_or_none(StateSchema().load, value)
    if documented is not None:
        documented.setdefault("bodies", {})
    assert _loaded_or_none(loaded_state, value) == documented, value


@settings(max_examples=400, deadline=None)
@given(_checks)
def test_quick_check_reads_what_the_schema_loads(value):
    _agree(quick_check, ValidityCheck(), value)


def test_quick_readers_take_the_plain_cases():
    state = {"robot": [1, 2.5, 0], "bodies": {"box-1": [1.0, 2.0, -0.5]}}
    assert loaded_state(state) == {"robot": [1.0, 2.5, 0.0], "bodies": {"box-1": [1.0, 2.0, -0.5]}}
    assert quick_check({"state": state, "contacts": ["box-1"]}) == {
        "state": {"robot": [1.0, 2.5, 0.0], "bodies": {"box-1": [1.0, 2.0, -0.5]}}, "contacts": ["box-1"]}
    assert quick_check({"state": {"robot": [1, True, 0]}, "contacts": []}) is None  # left to the schema


@pytest.mark.parametrize("state, path", [
    ({"robot": [1, True, 0]}, ("robot", 1)), ({"robot": [1, 2]}, ("robot",)), ([], ()),
    ({"robot": [1, 2, 0], "bodies": {"box-1": [0, "1", 0]}}, ("bodies", "box-1", 1)),
    ({"robot": [1, 2, 0], "yaw": 0}, ("yaw",)), ({"bodies": {}}, ("robot",))])
def test_one_state_checker_names_the_same_field_in_process_and_over_http(client, state, path):
    """The knowledge base (BadInput's `where`) and the service (the problem's `field`) refuse a
    state with the one checker's words, at the same field."""
    with pytest.raises(BadInput) as err:
        read_state(state)
    where = err.value.where
    assert where == "state" + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path)
    answer = problem(client.post("/v1/inference", json={"scene_id": "a", "state": state}), 422)
    assert answer["field"] == where and err.value.reason in answer["detail"]


# --- the OpenAPI document says what the service accepts (issue 12) ---------------------------

import re  # noqa: E402

from kb.limits import MAX_BODIES, MAX_MAGNITUDE, MAX_NAME_LENGTH  # noqa: E402


def test_openapi_states_the_bounds_the_schemas_check(client):
    spec = client.get("/openapi.json").get_json()
    schemas = spec["components"]["schemas"]
    sphere, car = schemas["SphereRobot"]["properties"], schemas["CarRobot"]["properties"]
    assert sphere["max_speed"] == {"type": "number", "minimum": 0.0, "maximum": MAX_MAGNITUDE, "exclusiveMinimum": True}
    assert sphere["radius"]["exclusiveMinimum"] is True and "exclusiveMinimum" not in car["radius"]
    assert "max_force" in schemas["SphereRobot"]["required"] and "max_force" not in schemas["CarRobot"]["required"]
    scene = schemas["Scene"]["properties"]
    # the schema with more required fields first: generated clients take the first that reads a body
    assert [v["$ref"].rsplit("/", 1)[1] for v in scene["bodies"]["items"]["oneOf"]] == ["MovableBody", "FixedBody"]
    assert scene["bodies"]["maxItems"] == MAX_BODIES
    assert schemas["FixedBody"]["properties"]["movable"]["enum"] == [False]
    assert {"mass", "friction"} <= set(schemas["MovableBody"]["required"])
    assert schemas["MovableBody"]["properties"]["push_axes"]["uniqueItems"] is True
    name = schemas["Region"]["properties"]["name"]
    assert re.match(name["pattern"], "p1") and not re.match(name["pattern"], "and") and name["maxLength"] == MAX_NAME_LENGTH
    assert schemas["State"]["properties"]["bodies"]["maxProperties"] == MAX_BODIES
    shapes = [s["$ref"].rsplit("/", 1)[1] for s in schemas["EvaluateRequest"]["oneOf"]]
    assert shapes == ["EvaluateStoredScene", "EvaluateSentScene"] and set(schemas["EvaluateRequest"]) == {"oneOf"}
    assert [schemas[shape]["required"] for shape in shapes] == [["scene_id"], ["scene"]]
    (scene_id,) = spec["paths"]["/v1/scenes/{scene_id}"]["parameters"]
    assert scene_id["schema"]["maxLength"] == MAX_NAME_LENGTH
    assert "regions overlap" in spec["paths"]["/v1/scenes"]["post"]["description"]


@pytest.mark.parametrize("field, value", [("knowledge", 0), ("knowledge", 1), ("seed", 2.5), ("seed", -1),
                                          ("time_limit", 0), ("formula", "")])
def test_plan_requests_are_held_to_their_schema(client, auth, field, value):
    body = problem(client.post("/v1/plans", json={"scene_id": "a", field: value}, headers=auth), 422)
    assert body["field"] == field


@pytest.mark.parametrize("path, value, field", [
    (["robot", "max_speed"], 0, "robot.max_speed"), (["bodies", 0, "movable"], 0, "bodies[0].movable"),
    (["bodies", 0, "mass"], 1.0, "bodies[0].mass"), (["workspace", 0], -2e6, "workspace[0]"),
    (["regions", 0, "name"], "or", "regions[0].name")])
def test_scene_fields_beyond_the_schema_are_refused_by_it(client, auth, scene_doc, path, value, field):
    import copy

    doc = copy.deepcopy(scene_doc)
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    body = problem(client.post("/v1/scenes", json=doc, headers=auth), 422)
    assert body["field"] == field and body["errors"]


def test_contact_names_are_held_to_the_schema_in_batches_too(client):
    check = {"state": {"robot": [5, 5, 0]}, "contacts": ["x" * (MAX_NAME_LENGTH + 1)]}
    body = problem(client.post("/v1/validity/batch", json={"scene_id": "a", "checks": [check]}), 422)
    assert body["field"] == "checks[0].contacts[0]"
