"""POST /v1/automaton in-process (flaskr-style `client`): the same answer as `ontoplan automaton
--json`, plus a trace's run; bad letters and formulas named by field and position."""

from __future__ import annotations

import json

import pytest

from ontoplan.cli import main
from test_api import problem


def test_automaton_answers_as_the_command_line(client, capsys):
    formula, props = "F (p1 & F (p2 & F (p3 | p4)))", ["p1", "p2", "p3", "p4", "p5"]
    answer = client.post("/v1/automaton", json={"formula": formula, "props": props})
    assert answer.status_code == 200
    assert main(["automaton", "--formula", formula, "--props", ",".join(props), "--json"]) == 0
    assert answer.get_json() == json.loads(capsys.readouterr().out)


def test_automaton_runs_a_trace(client):
    trace = ["", "p1", "", "p2", "p4"]
    answer = client.post("/v1/automaton", json={"formula": "F (p1 & F (p2 & F p4))", "props": ["p3"],
                                                "trace": trace}).get_json()
    assert answer["run"] == [0, 1, 1, 2, 3] and answer["accepted"] is True
    assert answer["accepting"] == [3] and answer["distance"][0] == 3
    unfinished = client.post("/v1/automaton", json={"formula": "F (p1 & F p2)", "trace": ["p2", "p1"]}).get_json()
    assert unfinished["run"] == [0, 1] and unfinished["accepted"] is False
    rejected = client.post("/v1/automaton", json={"formula": "G !p2 & F p1", "trace": ["", "p2", "p1"]}).get_json()
    assert rejected["run"] == [0, None, None] and rejected["accepted"] is False
    empty = client.post("/v1/automaton", json={"formula": "F p1", "trace": []}).get_json()
    assert empty["run"] == [] and empty["accepted"] is False  # the empty trace satisfies nothing


@pytest.mark.parametrize("body, field", [
    ({"formula": "F p1", "props": ["p2", "X"]}, "props[1]"),
    ({"formula": "F p1", "props": ["p2"], "trace": ["p1", "p9"]}, "trace[1]"),
    ({"formula": "F p1", "trace": ["p1", 3]}, "trace[1]"),
    ({"formula": ""}, "formula"),
    ({"props": ["p1"]}, "formula"),
    ({"formula": "F p1", "letters": []}, "letters")])
def test_automaton_names_the_bad_field(client, body, field):
    assert problem(client.post("/v1/automaton", json=body), 422)["field"] == field


def test_automaton_names_the_position_in_a_bad_formula(client):
    assert problem(client.post("/v1/automaton", json={"formula": "F (p1 &) | p2"}), 422)["position"] == 7
    assert problem(client.post("/v1/automaton", json={"formula": "G F p1"}), 422)["position"] == 0


def test_the_openapi_document_has_it(client):
    assert "/v1/automaton" in client.get("/openapi.json").get_json()["paths"]
