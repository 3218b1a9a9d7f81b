"""Hostile input over HTTP (issue 12), against a real `ontoplan serve`: every case a 4xx
problem+json naming the field or position, or a 503 saying what to do, never a 500; the service
keeps answering small requests while expensive ones are refused or stopped."""

import copy
import json
import os
import socket
import threading

import pytest
import requests

from api.automaton import LIGHT_LETTERS
from conftest import ServerProcess
from kb.limits import (MAX_DOCUMENT_DEPTH, MAX_DOCUMENT_VALUES, MAX_FORMULA_DEPTH, MAX_INTEGER_DIGITS, MAX_MAGNITUDE,
                       MAX_NORMAL_FORM_SIZE)
from kb.local import SCENES_KEPT

PROBLEM = "application/problem+json"
DEEP_BODY = '{"scene_id": ' + "[" * 100_000 + "]" * 100_000 + "}"
POSTS = ["/v1/scenes", "/v1/evaluate", "/v1/inference", "/v1/validity", "/v1/validity/batch",
         "/v1/query", "/v1/plans", "/v1/automaton"]  # the automaton's parser was json's own: a 500


def problem(response, status, kind=None) -> dict:
    assert response.status_code == status, response.text[:500]
    assert response.headers["Content-Type"].startswith(PROBLEM)
    body = response.json()
    if kind is not None:
        assert body["type"] == f"urn:ontoplan:problem:{kind}", body
    return body


@pytest.fixture(scope="module")
def stored(server, scene_doc):
    r = requests.put(f"{server.url}/v1/scenes/scenario-a", json=scene_doc, headers=server.headers, timeout=30)
    assert r.status_code in (200, 201), r.text
    return "scenario-a"


def post(server, path, body, **kw):
    data = body if isinstance(body, str) else json.dumps(body)
    return requests.post(f"{server.url}{path}", data=data, timeout=60,
                         headers={"Content-Type": "application/json", **server.headers}, **kw)


@pytest.mark.parametrize("path", POSTS)
def test_json_nested_100k_deep_is_422_on_every_post(server, path):
    body = problem(post(server, path, DEEP_BODY), 422, "limit-exceeded")
    first_too_deep = DEEP_BODY.index("[") + MAX_DOCUMENT_DEPTH - 1  # the object is a level too
    assert body["limit"] == MAX_DOCUMENT_DEPTH and body["position"] == first_too_deep


@pytest.mark.parametrize("path", POSTS)
def test_integers_of_5000_digits_are_422_on_every_post(server, path):
    text = '{"scene_id": "scenario-a", "limit": ' + "9" * 5000 + "}"
    body = problem(post(server, path, text), 422, "limit-exceeded")
    assert body["limit"] == MAX_INTEGER_DIGITS and body["position"] == text.index("9")


def raw_request(server, data: bytes) -> tuple[int, dict, bytes]:
    """Send bytes as they are (requests would not send them) and read the answer whole."""
    host, port = server.url.removeprefix("http://").split(":")
    answer = b""
    with socket.create_connection((host, int(port)), timeout=10) as conn:
        try:  # a server that answers before it has read everything may reset the connection
            conn.sendall(data)
            conn.shutdown(socket.SHUT_WR)
            while chunk := conn.recv(65536):
                answer += chunk
        except (BrokenPipeError, ConnectionResetError):
            pass
    head, _, body = answer.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = dict(line.split(": ", 1) for line in lines[1:])
    return int(lines[0].split()[1]), headers, body


@pytest.mark.parametrize("data, status, kind", [
    (b"GARBAGE\r\n\r\n", 400, "bad-request"),
    (b"POST /v1/evaluate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
     b"Transfer-Encoding: chunked\r\n\r\nzz\r\nabc\r\n0\r\n\r\n", 400, "bad-request"),
    (b"POST /v1/evaluate HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n", 400, "bad-request"),
], ids=["request-line", "chunk", "content-length"])
def test_requests_the_http_server_cannot_read_are_problems_too(server, data, status, kind):
    answered, headers, body = raw_request(server, data)  # waitress's own answers were text/plain
    assert answered == status and headers["Content-Type"] == PROBLEM
    assert json.loads(body)["type"] == f"urn:ontoplan:problem:{kind}"


def test_a_key_given_twice_is_422_naming_it(server, stored):
    body = problem(post(server, "/v1/evaluate", '{"scene_id": "%s", "formula": "F p1", "formula": "F p2"}' % stored), 422)
    assert body["field"] == "formula" and "more than once" in body["detail"]


@pytest.mark.parametrize("formula", ["F " * 499 + "p1", " | ".join(["p1", "p2"] * 260)], ids=["nested", "chain"])
def test_formulas_beyond_the_depth_limit_are_422(server, stored, formula):
    for path in ("/v1/evaluate", "/v1/plans"):  # a plan job is refused, not started to fail
        body = problem(post(server, path, {"scene_id": stored, "formula": formula}), 422, "limit-exceeded")
        assert body["limit"] == MAX_FORMULA_DEPTH and 0 < body["position"] < len(formula)


def test_chains_of_iff_are_422_not_a_500_or_a_time_out(server, stored):
    formula = " <-> ".join(["p1", "p2"] * 12)  # 2^23 copies of p1 in its negation normal form
    for path, body in (("/v1/automaton", {"formula": formula}), ("/v1/evaluate", {"scene_id": stored, "formula": formula})):
        body = problem(post(server, path, body), 422, "limit-exceeded")
        assert body["limit"] == MAX_NORMAL_FORM_SIZE and formula[body["position"]:].startswith("<->")


def test_yaml_uploads_nested_or_alias_bombs_are_422(server, scene_doc):
    import yaml

    levels = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
        f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9))  # 9^9 values
    bomb = levels + yaml.safe_dump({**scene_doc, "name": "BOMB"}).replace("BOMB", "*a8")
    deep = "name: " + "[" * 100_000 + "]" * 100_000 + "\n"
    def upload(text):
        return requests.post(f"{server.url}/v1/scenes", data=text, timeout=60,
                             headers={"Content-Type": "application/yaml", **server.headers})

    assert problem(upload(bomb), 422, "limit-exceeded")["limit"] == MAX_DOCUMENT_VALUES
    assert "nesting depth" in problem(upload(deep), 422, "bad-scene")["detail"]  # libyaml stops at 1000
    assert "BOMB" not in requests.get(f"{server.url}/v1/scenes", timeout=10).text


def test_huge_coordinates_are_422(server, scene_doc):
    doc = copy.deepcopy(scene_doc)
    doc["regions"][0]["polygon"][0] = [1e308, 1e308]
    for method, path in (("post", "/v1/scenes"), ("put", f"/v1/scenes/{doc['name']}")):
        body = problem(getattr(requests, method)(f"{server.url}{path}", json=doc, headers=server.headers,
                                                 timeout=30), 422)
        assert body["field"] == "regions[0].polygon[0][0]" and str(MAX_MAGNITUDE) in body["detail"]
    assert problem(post(server, "/v1/evaluate", {"scene": doc}), 422)["field"] == "scene.regions[0].polygon[0][0]"


def test_huge_coordinates_in_states_are_422(server, stored):
    """A state's poses are held to the magnitude of a scene's numbers: 1e308 is no place to be."""
    cases = [("/v1/inference", {"state": {"robot": [1e308, 1.0, 0.0]}}, "state.robot[0]"),
             ("/v1/validity", {"state": {"robot": [1.0, 1.0, 0.0], "bodies": {"box-1": [2.0, -2e6, 0.0]}},
                               "contacts": []}, "state.bodies.box-1[1]"),
             ("/v1/validity/batch", {"checks": [{"state": {"robot": [1.0, 1.0, 1e7]}, "contacts": []}]},
              "checks[0].state.robot[2]")]
    for path, body, field in cases:
        answer = problem(post(server, path, {"scene_id": stored, **body}), 422)
        assert answer["field"] == field and "1e+06" in answer["detail"], answer


def test_scene_ids_longer_than_a_name_are_404_in_paths_and_422_in_bodies(server, scene_doc):
    long_id = "a" * 300
    for method in ("get", "put", "delete"):
        problem(getattr(requests, method)(f"{server.url}/v1/scenes/{long_id}", json=scene_doc,
                                          headers=server.headers, timeout=10), 404, "not-found")
    problem(requests.get(f"{server.url}/v1/scenes/{long_id}/ontology", timeout=10), 404, "not-found")
    assert problem(post(server, "/v1/scenes", dict(scene_doc, name=long_id)), 422)["field"] == "name"
    assert problem(post(server, "/v1/evaluate", {"scene_id": long_id}), 422)["field"] == "scene_id"


def test_a_corrupt_scene_file_is_left_out_of_the_list(server, scene_doc):
    broken = server.data_dir / "scenes" / "broken.json"
    broken.write_text("{not json")
    try:
        listed = requests.get(f"{server.url}/v1/scenes", timeout=10)
        assert listed.status_code == 200 and "broken" not in [s["id"] for s in listed.json()["scenes"]]
        problem(requests.get(f"{server.url}/v1/scenes/broken", timeout=10), 404, "unknown-scene")
        put = requests.put(f"{server.url}/v1/scenes/broken", json=dict(scene_doc, name="broken"),
                           headers=server.headers, timeout=30)  # a PUT replaces what cannot be read
        assert put.status_code == 201 and put.json()["revision"] == 1
    finally:
        requests.delete(f"{server.url}/v1/scenes/broken", headers=server.headers, timeout=10)


def test_files_in_the_data_directory_that_are_not_records_are_left_out(server, scene_doc):
    scenes = server.data_dir / "scenes"
    good = json.loads((scenes / "scenario-a.json").read_text()) if (scenes / "scenario-a.json").exists() else None
    record = {"id": "scenario-a", "revision": 1, "source": "json", "scene": scene_doc, "owl": None}
    os.mkfifo(scenes / "fifo.json")  # its open waited for a writer, holding the store's lock
    (scenes / "dir.json").mkdir()
    (scenes / "copied.json").write_text(json.dumps(good or record))  # another id's record
    (scenes / "revision.json").write_text(json.dumps(dict(record, id="revision", revision="x",
                                                           scene=dict(scene_doc, name="revision"))))
    (scenes / "owl.json").write_text(json.dumps(dict(record, id="owl", owl=5, scene=dict(scene_doc, name="owl"))))
    odd = ["fifo", "dir", "copied", "revision", "owl"]
    try:
        listed = requests.get(f"{server.url}/v1/scenes", timeout=10)  # the string revision was a 500
        assert listed.status_code == 200 and not set(odd) & {s["id"] for s in listed.json()["scenes"]}
        for scene_id in odd:
            problem(requests.get(f"{server.url}/v1/scenes/{scene_id}/ontology", timeout=10), 404, "unknown-scene")
        for method in ("put", "delete"):  # a directory in the way was a 500
            r = getattr(requests, method)(f"{server.url}/v1/scenes/dir", json=dict(scene_doc, name="dir"),
                                          headers=server.headers, timeout=10)
            assert problem(r, 409, "scene-unwritable")["field"] == "scene_id"
        put = requests.put(f"{server.url}/v1/scenes/fifo", json=dict(scene_doc, name="fifo"),
                           headers=server.headers, timeout=10)
        assert put.status_code == 201 and (scenes / "fifo.json").is_file()
    finally:
        for scene_id in odd:
            path = scenes / f"{scene_id}.json"
            path.rmdir() if path.is_dir() else path.unlink(missing_ok=True)


def test_query_answers_too_large_are_422(server):
    goal = "findall(A0, (findall(97, between(1, 90000, _), Cs), atom_codes(A0, Cs)), [A]), between(1, 600, N)"
    body = problem(post(server, "/v1/query", {"goal": goal, "limit": 1000}), 422, "query-answer-too-large")
    assert body["field"] == "limit"
    small = post(server, "/v1/query", {"goal": goal.replace("90000", "90"), "limit": 1000})
    assert small.status_code == 200 and len(small.json()["answers"]) == 600


def test_a_huge_integer_answer_is_422_before_it_is_written_out(server):
    r = post(server, "/v1/query", {"goal": "X is 2**100000000"})  # 30 million digits: 8 s to write
    body = problem(r, 422, "query-answer-too-large")
    assert body["field"] == "limit" and r.elapsed.total_seconds() < 3
    small = post(server, "/v1/query", {"goal": "X is 2**100"})
    assert small.status_code == 200 and small.json()["answers"] == [{"X": 2**100}]


def test_an_answer_of_shared_subterms_is_422_and_leaves_no_worker_writing_it(server):
    goal = "X0 = a, " + ", ".join(f"X{i} = f(X{i - 1}, X{i - 1})" for i in range(1, 41))  # 2^40 nodes
    r = post(server, "/v1/query", {"goal": goal, "limit": 1})  # it was written out for hours
    assert problem(r, 422, "query-answer-too-large")["field"] == "limit" and r.elapsed.total_seconds() < 5
    small = post(server, "/v1/query", {"goal": goal.replace("41", "4").split(", X4 ")[0]})
    assert small.status_code == 200 and small.json()["answers"][0]["X3"] == "f(f(f(a,a),f(a,a)),f(f(a,a),f(a,a)))"


@pytest.mark.parametrize("change, field", [
    (lambda s: s["robot"].update(start=[50.0, 50.0, 0.0]), "robot.start"),
    (lambda s: s["robot"].update(start=[3.1, 1.5, 0.0]), "robot.start"),
    (lambda s: s["bodies"][-1]["box"].update(center=[20.0, 20.0]), "bodies[15].box"),
    (lambda s: s["bodies"][-1]["box"].update(center=[9.9, 5.0]), "bodies[15].box"),
    (lambda s: s["robot"].update(start=[2.85, 1.5, 0.0]), "robot.start"),
])
def test_impossible_scenes_are_422(server, scene_doc, change, field):
    doc = copy.deepcopy(scene_doc)
    change(doc)
    assert problem(post(server, "/v1/scenes", doc), 422, "bad-scene")["field"] == field
    assert problem(post(server, "/v1/evaluate", {"scene": doc}), 422, "bad-scene")["field"] == field


def test_inline_scenes_are_unloaded_least_recently_used_first(server, scene_doc):
    for i in range(SCENES_KEPT + 8):  # each a scene of its own (its name is in its id)
        r = post(server, "/v1/evaluate", {"scene": dict(scene_doc, name=f"inline-{i}")})
        assert r.status_code == 200, r.text
    count = post(server, "/v1/query", {"goal": "aggregate_all(count, scene_loaded(_, _), N)"}).json()
    assert count["answers"][0]["N"] <= SCENES_KEPT
    assert post(server, "/v1/evaluate", {"scene": dict(scene_doc, name="inline-0")}).status_code == 200


def test_a_plan_whose_automaton_is_too_large_fails_as_bad_input(server, scene_doc):
    doc = copy.deepcopy(scene_doc)
    doc["name"] = "many-regions"
    doc["regions"] = [{"name": f"q{i}", "polygon": [[4 + i * 0.1, 4], [4.05 + i * 0.1, 4], [4.05 + i * 0.1, 4.05]]}
                      for i in range(18)]
    doc["formula"] = " & ".join(f"F q{i}" for i in range(18))
    assert post(server, "/v1/scenes", doc).status_code == 201
    job = post(server, "/v1/plans", {"scene_id": "many-regions", "time_limit": 5})
    assert job.status_code == 202, job.text
    url = f"{server.url}/v1/plans/{job.json()['id']}"
    for _ in range(600):
        status = requests.get(url, timeout=10).json()
        if status["status"] not in ("queued", "running"):
            break
        threading.Event().wait(0.2)
    assert status["status"] == "failed" and status["error"]["type"].endswith("limit-exceeded")
    requests.delete(f"{server.url}/v1/scenes/many-regions", headers=server.headers, timeout=10)


# --- a service with one slot for expensive requests and almost no time to reason -------------


@pytest.fixture(scope="module")
def strict(tmp_path_factory):
    with ServerProcess(tmp_path_factory.mktemp("strict"),
                       options=("--heavy-requests", "1", "--time-limit", "0.001")) as proc:
        yield proc


def test_reasoning_past_its_time_limit_is_503_and_leaves_the_service_answering(strict, scene_doc):
    body = problem(requests.post(f"{strict.url}/v1/evaluate", json={"scene": scene_doc}, timeout=30), 503,
                   "reasoning-time-limit")
    assert "0.001 s" in body["detail"]
    assert requests.get(f"{strict.url}/health", timeout=10).json()["status"] == "ok"


def test_expensive_requests_beyond_the_slots_are_503_while_small_ones_answer(strict):
    spin = {"goal": "between(1, inf, X), X < 0", "time_limit": 3}

    def hold_the_slot():  # asked again while a small request below holds the slot
        while requests.post(f"{strict.url}/v1/query", json=spin, timeout=30).status_code == 503:
            pass

    first = threading.Thread(target=hold_the_slot)
    first.start()
    busy = health = None
    while first.is_alive() and busy is None:  # the first holds the one slot for 3 s
        r = requests.post(f"{strict.url}/v1/query", json={"goal": "X = 1"}, timeout=30)
        if r.status_code == 503:
            busy = r
            health = requests.get(f"{strict.url}/health", timeout=10)
    first.join()
    assert busy is not None, "no request was refused while the slot was taken"
    assert problem(busy, 503, "busy") and busy.headers["Retry-After"] == "1"
    assert health.status_code == 200
    with_token = requests.post(f"{strict.url}/v1/query", json={"goal": "X = 1"}, headers=strict.headers, timeout=30)
    assert with_token.status_code == 200 and with_token.json()["answers"] == [{"X": 1}]


def test_automata_over_many_letters_are_expensive_requests(strict):
    spin = {"goal": "between(1, inf, X), X < 0", "time_limit": 2}
    many = {"formula": "F p1", "props": [f"r{i}" for i in range(LIGHT_LETTERS)]}  # and p1, ""
    few = {"formula": "F p1", "props": ["r1"]}
    outcome = {}

    def hold_the_slot():
        while requests.post(f"{strict.url}/v1/query", json=spin, timeout=30).status_code == 503:
            pass

    holder = threading.Thread(target=hold_the_slot)
    holder.start()
    while holder.is_alive() and "busy" not in outcome:
        r = requests.post(f"{strict.url}/v1/automaton", json=many, timeout=30)
        if r.status_code == 503:
            outcome["busy"] = r
            outcome["few"] = requests.post(f"{strict.url}/v1/automaton", json=few, timeout=30)
    holder.join()
    assert "busy" in outcome, "the automaton over many letters never waited for the slot"
    assert problem(outcome["busy"], 503, "busy") and outcome["few"].status_code == 200
    assert requests.post(f"{strict.url}/v1/automaton", json=many, headers=strict.headers, timeout=30).status_code == 200


# --- round 3 (issue 19): names, numbers ------------------------------------------------------

NEWLINE_NAMES = ["box-1\n", "box-1\r\n", "box\n-1", "x\u0001", 'a"b']


@pytest.mark.parametrize("name", NEWLINE_NAMES)
def test_a_body_name_with_a_control_character_is_422_without_a_token(server, scene_doc, name):
    doc = copy.deepcopy(scene_doc)
    doc["bodies"][-1]["name"] = name  # a final newline passed `^...$`: a 500 from the rule base's JSON
    r = requests.post(f"{server.url}/v1/evaluate", json={"scene": doc}, timeout=30)
    assert problem(r, 422)["field"] == "scene.bodies[15].name"
    doc["bodies"][-1]["name"] = "box-1"
    doc["regions"][0]["name"] = name.replace("box-1", "p1")
    r = requests.post(f"{server.url}/v1/evaluate", json={"scene": doc}, timeout=30)
    assert problem(r, 422)["field"] == "scene.regions[0].name"


@pytest.mark.parametrize("content_type", ["application/json", "application/yaml", "application/rdf+xml"])
def test_a_scene_named_with_a_final_newline_is_not_stored(server, scene_doc, content_type):
    import yaml

    from kb.rdfxml_writer import scene_to_owl
    from kb.scene import scene_from_dict

    doc = dict(scene_doc, name="nl\n")  # it was stored as scenes/nl\n.json, then could not be reached
    text = {"application/json": json.dumps(doc), "application/yaml": yaml.safe_dump(doc),
            "application/rdf+xml": scene_to_owl(scene_from_dict(dict(scene_doc, name="nl"))).replace(
                ">nl</op:sceneName>", ">nl&#10;</op:sceneName>")}[content_type]
    for method, path in (("post", "/v1/scenes"), ("put", "/v1/scenes/nl")):
        r = getattr(requests, method)(f"{server.url}{path}", data=text.encode(), timeout=30,
                                      headers={"Content-Type": content_type, **server.headers})
        assert problem(r, 422)["field"] == ("body: name" if content_type.endswith("xml") else "name"), r.text
    assert [p.name for p in (server.data_dir / "scenes").glob("nl*")] == []
    assert "nl" not in [s["id"] for s in requests.get(f"{server.url}/v1/scenes", timeout=10).json()["scenes"]]
    problem(requests.get(f"{server.url}/v1/scenes/nl%0A", timeout=10), 404, "not-found")


@pytest.mark.parametrize("path, body, field", [
    ("/v1/evaluate", {"scene_id": "scenario-a\n"}, "scene_id"),
    ("/v1/inference", {"scene_id": "scenario-a\n", "state": {"robot": [1, 1, 0]}}, "scene_id"),
    ("/v1/validity", {"scene_id": "scenario-a", "state": {"robot": [1, 1, 0]}, "contacts": ["box-1\n"]}, "contacts[0]"),
    ("/v1/validity/batch", {"scene_id": "scenario-a", "checks": [{"state": {"robot": [1, 1, 0]},
                                                                   "contacts": ["box-1", "x\u0001"]}]}, "checks[0].contacts[1]"),
    ("/v1/automaton", {"formula": "F p1", "props": ["p2\n"]}, "props[0]"),
    ("/v1/automaton", {"formula": "F p1", "trace": ["p1", "p1\n"]}, "trace[1]"),
    ("/v1/automaton", {"formula": "F p1", "trace": ["\n"]}, "trace[0]"),
    ("/v1/query", {"goal": "true", "scene_id": "scenario-a\n"}, "scene_id"),
    ("/v1/plans", {"scene_id": "scenario-a\n"}, "scene_id"),
], ids=["evaluate", "inference", "validity", "validity-batch", "props", "trace", "empty-letter", "query", "plans"])
def test_every_name_or_id_of_a_request_is_held_to_the_whole_pattern(server, stored, path, body, field):
    assert problem(post(server, path, body), 422)["field"] == field


def test_a_contact_that_names_no_body_is_still_a_violation(server, stored):
    body = {"scene_id": stored, "state": {"robot": [1, 1, 0]}, "contacts": ['a"b', "ünïcode 日本"]}
    answer = post(server, "/v1/validity", body).json()  # only control characters are refused
    assert [v["reason"] for v in answer["violations"]] == ["unknown-body"] * 2


@pytest.mark.parametrize("body, field", [
    ({"worlds": 1.5}, "worlds"), ({"robustness": 2.9}, "robustness"), ({"worlds": "3"}, "worlds"),
    ({"robustness": True}, "robustness"), ({"seed": 3.0}, "seed"), ({"model_error": "0.1"}, "model_error"),
    ({"pose_error": True}, "pose_error"), ({"actuation_error": "0"}, "actuation_error"),
    ({"time_limit": "5"}, "time_limit"),
], ids=lambda v: json.dumps(v) if isinstance(v, dict) else v)
def test_every_number_of_a_plan_request_is_a_json_number_of_its_kind(server, stored, body, field):
    r = post(server, "/v1/plans", {"scene_id": stored, "time_limit": 1, **body})  # 1.5 was taken as 1
    assert problem(r, 422, "invalid-request")["field"] == field


@pytest.mark.parametrize("body, field", [
    ({"limit": 1.5}, "limit"), ({"limit": "3"}, "limit"), ({"time_limit": "2"}, "time_limit"),
    ({"time_limit": False}, "time_limit"),
])
def test_every_number_of_a_query_is_a_json_number_of_its_kind(server, body, field):
    assert problem(post(server, "/v1/query", {"goal": "X = 1", **body}), 422, "invalid-request")["field"] == field


def test_numbers_of_an_inline_scene_are_json_numbers(server, scene_doc):
    doc = copy.deepcopy(scene_doc)
    doc["robot"]["max_force"] = "10.0"
    assert problem(post(server, "/v1/evaluate", {"scene": doc}), 422)["field"] == "scene.robot.max_force"


# --- round 3 (issue 19): what one query may allocate ----------------------------------------


def test_long_lists_come_back_as_arrays(server):
    r = post(server, "/v1/query", {"goal": "numlist(1, 10000, L)"})  # it was the text "[1,2,…,63|...]"
    assert r.status_code == 200 and r.json() == {"answers": [{"L": list(range(1, 10001))}], "more": False}
    deep = "L = " + "[" * 40 + "a" + "]" * 40
    body = problem(post(server, "/v1/query", {"goal": deep}), 422, "query-answer-too-large")
    assert body["limit"] == 32 and "nested deeper than 32" in body["detail"]
    big = problem(post(server, "/v1/query", {"goal": "numlist(1, 2000000, L)", "time_limit": 5}), 422,
                  "query-answer-too-large")
    assert big["field"] == "limit"


def doubling(predicate: str, start: str, times: int = 40) -> str:
    return f"S0 = {start}, " + ", ".join(f"{predicate}(S{i - 1}, S{i - 1}, S{i})" for i in range(1, times + 1)) + ", fail"


@pytest.mark.parametrize("goal, resource", [
    (doubling("string_concat", '"ab"'), "text_length"),  # it ran 12.5 s against a 10 s limit
    (doubling("atom_concat", "ab"), "text_length"),  # 17 s, and 3.5 GB of atoms
    (doubling("append", "[a, b]"), "stack"),
    ("X is 2**100000000, atom_length(X, _)", "text_length"),  # 15 s to turn into text
    ("findall(0'a, between(1, 900000, _), Cs), atom_codes(A, Cs), sub_atom(A, _, 450000, _, _), fail", "atom_text"),
], ids=["strings", "atoms", "lists", "integer", "atom-text"])
def test_a_query_that_would_outgrow_its_memory_is_stopped_within_its_time_limit(server, goal, resource):
    r = post(server, "/v1/query", {"goal": goal, "time_limit": 10})
    body = problem(r, 422, "query-resource-limit")
    assert body["resource"] == resource and body["field"] == "goal"
    assert r.elapsed.total_seconds() < 10 * 1.1


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS")) / 1024


def test_queries_that_make_millions_of_atoms_do_not_keep_the_memory(tmp_path):
    goal = "findall(A, (between(1, 30000000, I), atom_concat(qa, I, A)), _)"  # 40-70 MB kept per query
    with ServerProcess(tmp_path, options=("--threads", "2", "--heavy-requests", "1")) as two:
        def ask():  # stopped at its time limit, or at the atoms a query may make if that comes first
            r = post(two, "/v1/query", {"goal": goal, "time_limit": 1.5})
            assert problem(r, 422)["type"].endswith(("query-time-limit", "query-resource-limit"))
            assert r.elapsed.total_seconds() < 1.5 * 1.1 + 0.2
        post(two, "/v1/query", {"goal": "true"})  # the query rules are loaded with the first query
        for _ in range(3):  # each worker thread's stacks and heap at their largest
            ask()
        warm = rss_mb(two.process.pid)
        for _ in range(6):
            ask()
        assert rss_mb(two.process.pid) - warm < 30


# --- round 3 (issue 19): slow clients, large bodies -------------------------------------------


def test_health_answers_while_more_slow_clients_than_connections_hold_theirs(tmp_path):
    from ontoplan.commands.serve import MAX_CONNECTIONS

    with ServerProcess(tmp_path) as slow:
        host, port = slow.url.removeprefix("http://").split(":")
        clients, stop = [], threading.Event()
        for _ in range(MAX_CONNECTIONS + 50):  # each sends a header line now and then, never the end
            conn = socket.create_connection((host, int(port)), timeout=10)
            conn.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n")
            clients.append(conn)

        def trickle():
            while not stop.wait(2):
                for conn in clients:
                    try:
                        conn.sendall(b"X-Slow: 1\r\n")
                    except OSError:
                        pass  # closed by the service to let others in

        feeder = threading.Thread(target=trickle, daemon=True)
        feeder.start()
        try:
            for _ in range(5):  # waitress stopped accepting at 100 connections: no answer at all
                health = requests.get(f"{slow.url}/health", timeout=5)
                assert health.status_code == 200 and health.elapsed.total_seconds() < 2
                threading.Event().wait(1)
        finally:
            stop.set()
            feeder.join()
            for conn in clients:
                conn.close()


def open_descriptors(pid: int, folder) -> list[str]:
    """The files under `folder` a process holds open (a temporary file is deleted at once, so
    only /proc sees it)."""
    found = []
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith(str(folder)):
            found.append(target)
    return found


def test_a_body_over_the_limit_is_refused_from_its_content_length_before_it_is_read(tmp_path, monkeypatch):
    from api.app import MAX_BODY

    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setenv("TMPDIR", str(temporary))  # where waitress buffers a large body
    with ServerProcess(tmp_path) as big:
        host, port = big.url.removeprefix("http://").split(":")
        with socket.create_connection((host, int(port)), timeout=10) as conn:
            conn.sendall(b"POST /v1/scenes HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                         b"Content-Length: %d\r\n\r\n" % (59 * 1024 * 1024))
            answer = b""  # answered with none of the body sent: waitress read 64 MiB to a temporary file first
            while chunk := conn.recv(65536):
                answer += chunk
            assert open_descriptors(big.process.pid, temporary) == []
        status, _, rest = answer.partition(b"\r\n")
        assert status.split()[1] == b"413" and b"Content-Type: application/problem+json" in rest
        assert json.loads(rest.partition(b"\r\n\r\n")[2])["type"] == "urn:ontoplan:problem:body-too-large"
        exactly = requests.post(f"{big.url}/v1/evaluate", data=b" " * (MAX_BODY - 2) + b"{}",
                                headers={"Content-Type": "application/json"}, timeout=30)
        assert problem(exactly, 422)["field"] == "scene_id"  # a body of the limit is read


# --- round 3 (issue 19): defensive headers ----------------------------------------------------


def test_an_uploaded_owl_is_served_back_as_a_file_that_runs_nothing(server, scene_doc):
    from kb.rdfxml_writer import scene_to_owl
    from kb.scene import scene_from_dict

    owl = scene_to_owl(scene_from_dict(dict(scene_doc, name="scripted"))).replace(
        "</rdf:RDF>", '<rdf:Description rdf:about="http://www.ontoplan.org/scenes/scripted.owl">'
        '<rdfs:comment xmlns:rdfs="http://www.w3.org/2000/01/rdf-schema#" rdf:parseType="Literal">'
        '<script xmlns="http://www.w3.org/1999/xhtml">alert(localStorage.token)</script></rdfs:comment>'
        "</rdf:Description></rdf:RDF>")
    put = requests.put(f"{server.url}/v1/scenes/scripted", data=owl.encode(), timeout=30,
                       headers={"Content-Type": "application/rdf+xml", **server.headers})
    assert put.status_code == 201, put.text
    served = requests.get(f"{server.url}/v1/scenes/scripted/ontology", timeout=10)
    assert "<script" in served.text  # served verbatim, as Protégé wrote it, but never as a page:
    assert served.headers["X-Content-Type-Options"] == "nosniff"
    assert served.headers["Content-Disposition"] == 'attachment; filename="scripted.owl"'
    policy = served.headers["Content-Security-Policy"]
    assert "default-src 'none'" in policy and "sandbox" in policy
    requests.delete(f"{server.url}/v1/scenes/scripted", headers=server.headers, timeout=10)


def test_every_answer_carries_the_defensive_headers(server, stored):
    from api.page import CONTENT_SECURITY_POLICY

    answers = [requests.get(f"{server.url}{path}", timeout=10) for path in
               ("/health", "/v1/scenes", f"/v1/scenes/{stored}", "/openapi.json", "/v1/nowhere",
                "/v1/plans/0123456789ab", "/v1/query/predicates")]
    answers += [post(server, "/v1/evaluate", {"scene_id": stored}), post(server, "/v1/evaluate", "{bad")]
    headers = [(a.url, a.headers) for a in answers]
    headers.append(("waitress's own", raw_request(server, b"GARBAGE\r\n\r\n")[1]))
    for url, said in headers:
        assert said["X-Content-Type-Options"] == "nosniff", url
        assert said["Content-Security-Policy"].startswith("default-src 'none'"), url
    page = requests.get(f"{server.url}/", timeout=10)  # the page keeps its own policy
    assert page.headers["Content-Security-Policy"] == CONTENT_SECURITY_POLICY
    assert page.headers["X-Content-Type-Options"] == "nosniff"


# --- round 3 (issue 19): nothing stored that cannot be used; YAML's names; a job's scene --------


@pytest.mark.parametrize("formula, position", [("F zz9", 2), ("F (p1 &", 7), ("G F p1", 0), ("F " * 300 + "p1", None)],
                         ids=["unknown-region", "syntax", "not-co-safe", "too-deep"])
def test_a_scene_whose_own_task_cannot_be_evaluated_is_not_stored(server, scene_doc, formula, position):
    doc = dict(scene_doc, name="badf", formula=formula)  # stored (201), then neither evaluated nor opened
    for method, path in (("post", "/v1/scenes"), ("put", "/v1/scenes/badf")):
        body = problem(getattr(requests, method)(f"{server.url}{path}", json=doc, headers=server.headers,
                                                 timeout=30), 422)
        assert body["field"] == "formula" and (position is None or body["position"] == position), body
    assert not (server.data_dir / "scenes" / "badf.json").exists()
    assert post(server, "/v1/evaluate", {"scene": doc, "formula": "F p1"}).status_code == 200  # not stored: as before


@pytest.mark.parametrize("media_type", ["application/yaml", "application/x-yaml", "text/yaml", "text/x-yaml"])
def test_every_name_of_yaml_is_read_as_yaml(server, scene_doc, media_type):
    import yaml

    doc = dict(scene_doc, name="yaml-types")  # application/x-yaml and text/yaml were 415
    r = requests.put(f"{server.url}/v1/scenes/yaml-types", data=yaml.safe_dump(doc), timeout=30,
                     headers={"Content-Type": f"{media_type}; charset=utf-8", **server.headers})
    assert r.status_code in (200, 201), r.text
    assert requests.get(f"{server.url}/v1/scenes/yaml-types", timeout=10).json()["name"] == "yaml-types"


def test_a_plan_job_says_which_revision_of_its_scene_it_plans_in(server, scene_doc):
    doc = dict(scene_doc, name="revised")
    first = requests.put(f"{server.url}/v1/scenes/revised", json=doc, headers=server.headers, timeout=30).json()
    job = post(server, "/v1/plans", {"scene_id": "revised", "time_limit": 2, "formula": "F p1"}).json()
    moved = copy.deepcopy(doc)
    moved["robot"]["start"] = [1.2, 1.0, 0.0]
    second = requests.put(f"{server.url}/v1/scenes/revised", json=moved, headers=server.headers, timeout=30).json()
    assert second["revision"] == first["revision"] + 1
    status = requests.get(f"{server.url}/v1/plans/{job['id']}", timeout=10).json()
    assert status["scene_revision"] == first["revision"]  # the one it was started on, replaced since
    later = post(server, "/v1/plans", {"scene_id": "revised", "time_limit": 2, "formula": "F p1"}).json()
    assert requests.get(f"{server.url}/v1/plans/{later['id']}", timeout=10).json()["scene_revision"] == second["revision"]
    for started in (job, later):  # and gone before the next test, which may need the queue empty
        url = f"{server.url}/v1/plans/{started['id']}"
        requests.delete(url, headers=server.headers, timeout=10)
        for _ in range(300):
            if requests.get(url, timeout=10).json()["status"] not in ("queued", "running"):
                break
            threading.Event().wait(0.1)
