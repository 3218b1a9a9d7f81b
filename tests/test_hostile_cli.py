"""Hostile input on the command line (issue 12): every case a clean refusal (exit 3, the JSON
error naming the field or position and the limit) or an answer, never a traceback."""

import json
import os
import subprocess

import pytest
import yaml

from conftest import ONTOPLAN
from kb.errors import LimitExceeded
from kb.limits import (MAX_AUTOMATON_STATES, MAX_BODIES, MAX_DOCUMENT_DEPTH, MAX_DOCUMENT_VALUES,
                       MAX_FORMULA_DEPTH, MAX_FORMULA_LENGTH, MAX_INTEGER_DIGITS, MAX_MAGNITUDE,
                       MAX_NAME_LENGTH, MAX_NORMAL_FORM_SIZE, MAX_PLAN_STEPS, MAX_REGIONS,
                       MAX_ROBUSTNESS_WORLDS, MAX_RUNS, MAX_SCENE_FILE_BYTES)
from kb.formulation import ONTOLOGY_FILE
from kb.paths import SCENES
from kb.scene import scene_from_dict
from kb.scene_files import load_scene
from ontoplan.cli import main

SCENARIO_A = str(SCENES / "scenario-a.yaml")
FORMULA_COMMANDS = {
    "evaluate": ["evaluate", SCENARIO_A, "--formula"],
    "check-trace": ["check-trace", "--trace", ",p1,p2", "--formula"],
    "automaton": ["automaton", "--formula"],
}


def refused(argv, capsys, kind="limit-exceeded") -> dict:
    """Run the command line; assert exit 3, one JSON error of `kind`, no traceback; the error."""
    assert main([*argv, "--json"]) == 3
    out, err = capsys.readouterr()
    error = json.loads(out)["error"]
    assert error["type"] == kind, error
    assert "Traceback" not in err and err.startswith("ontoplan ")
    return error


@pytest.fixture
def scene_a():
    return yaml.safe_load(open(SCENARIO_A))


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# --- formulas ---------------------------------------------------------------------------------

NESTED = "F " * 499 + "p1"  # 500 operators deep
CHAIN = " | ".join(["p1", "p2"] * 260)  # 520 operands, 519 operators deep
PARENTHESES = "(" * 500 + "p1" + ")" * 500


@pytest.mark.parametrize("command", FORMULA_COMMANDS)
@pytest.mark.parametrize("formula", [NESTED, CHAIN, PARENTHESES], ids=["nested", "chain", "parentheses"])
def test_formulas_nested_beyond_the_limit_are_refused(command, formula, capsys):
    error = refused([*FORMULA_COMMANDS[command], formula], capsys)
    assert error["limit"] == MAX_FORMULA_DEPTH and 0 < error["position"] < len(formula)


@pytest.mark.parametrize("command", FORMULA_COMMANDS)
def test_formulas_at_the_depth_limit_are_answered(command, capsys):
    for formula in ("F " * (MAX_FORMULA_DEPTH - 1) + "p1", " | ".join(["p1", "p2"] * (MAX_FORMULA_DEPTH // 2))):
        assert main([*FORMULA_COMMANDS[command], formula, "--json"]) == 0
        answer = json.loads(capsys.readouterr().out)
        assert answer["formula"] == formula  # the canonical text of both is the text given


def test_formulas_longer_than_the_limit_are_refused(capsys):
    formula = "F p1 | " * (MAX_FORMULA_LENGTH // 7) + "F p2"
    error = refused([*FORMULA_COMMANDS["evaluate"], formula], capsys)
    assert error["limit"] == MAX_FORMULA_LENGTH and error["position"] == MAX_FORMULA_LENGTH


IFF_CHAIN = " <-> ".join(["p1", "p2"] * 12)  # 23 operators deep, 2^23 copies of p1 in its normal form


@pytest.mark.parametrize("command", FORMULA_COMMANDS)
def test_chains_of_iff_are_refused_before_their_normal_form_is_built(command, capsys):
    error = refused([*FORMULA_COMMANDS[command], IFF_CHAIN], capsys)
    assert error["limit"] == MAX_NORMAL_FORM_SIZE and 0 < error["position"] < len(IFF_CHAIN)
    assert IFF_CHAIN[error["position"]:].startswith("<->")
    assert main([*FORMULA_COMMANDS[command], " <-> ".join(["p1", "p2"] * 5), "--json"]) == 0


def test_automata_beyond_the_limits_are_refused(capsys):
    conjunction = " & ".join(f"F q{i}" for i in range(18))  # 2^18 states
    assert refused(["automaton", "--formula", conjunction], capsys)["limit"] == MAX_AUTOMATON_STATES
    disjunctions = "F (" + " & ".join(f"(q{2 * i} | q{2 * i + 1})" for i in range(12)) + ")"  # 2^12 clauses
    assert refused(["automaton", "--formula", disjunctions], capsys)["where"] == "formula"
    letters = ",".join(f"r{i}" for i in range(1001))
    assert refused(["automaton", "--formula", "F q0", "--props", letters], capsys)["where"] == "--props"


# --- scene documents --------------------------------------------------------------------------


@pytest.mark.parametrize("suffix, text, kind", [
    (".json", '{"name": ' + "[" * 100_000 + "]" * 100_000 + "}", "limit-exceeded"),
    (".yaml", "name: " + "[" * 100_000 + "]" * 100_000 + "\n", "bad-scene"),  # libyaml stops at 1000
    (".yaml", "".join(" " * i + "a:\n" for i in range(1500)), "bad-scene"),
])
def test_documents_nested_100k_deep_are_refused(tmp_path, capsys, suffix, text, kind):
    error = refused(["evaluate", write(tmp_path, f"deep{suffix}", text)], capsys, kind)
    assert error.get("limit", MAX_DOCUMENT_DEPTH) == MAX_DOCUMENT_DEPTH
    assert "position" in error or error["where"].startswith("line ")


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_integers_of_5000_digits_are_refused(tmp_path, capsys, scene_a, suffix):
    text = json.dumps(scene_a) if suffix == ".json" else yaml.safe_dump(scene_a)
    text = text.replace("max_force: 10.0", "max_force: " + "9" * 5000).replace('"max_force": 10.0', '"max_force": ' + "9" * 5000)
    error = refused(["evaluate", write(tmp_path, f"digits{suffix}", text)], capsys)
    assert error["limit"] == MAX_INTEGER_DIGITS and ("position" in error or error["where"].startswith("line "))


@pytest.mark.parametrize("field", ["name", "workspace", "push_axes"])
def test_yaml_alias_bombs_are_refused(tmp_path, capsys, scene_a, field):
    levels = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
        f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9))  # 9^9 values
    scene_a["bodies"][-1]["push_axes"] = "BOMB" if field == "push_axes" else ["x", "y"]
    if field != "push_axes":
        scene_a[field] = "BOMB"
    bomb = write(tmp_path, "bomb.yaml", levels + yaml.safe_dump(scene_a).replace("BOMB", "*a8"))
    error = refused(["evaluate", bomb], capsys)
    assert error["limit"] == MAX_DOCUMENT_VALUES


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_a_key_given_twice_is_refused_not_one_value_dropped(tmp_path, capsys, scene_a, suffix):
    if suffix == ".json":  # the second name of bodies[0] was the one read
        text = json.dumps(scene_a).replace('"name": "r1-top-left"', '"name": "r1-top-left", "name": "other"', 1)
    else:
        text = yaml.safe_dump(scene_a) + "name: other\n"
    error = refused(["evaluate", write(tmp_path, f"twice{suffix}", text)], capsys, "bad-input")
    assert error["where"] == ("bodies[0].name" if suffix == ".json" else f"line {text.count(chr(10))}")
    assert "'name' is given more than once" in error["message"]


def test_yaml_merge_keys_may_still_be_overridden(tmp_path, capsys, scene_a):
    text = yaml.safe_dump(scene_a).replace("robot:\n", "robot:\n  <<: {radius: 0.5, mass: 2.0}\n", 1)
    assert main(["evaluate", write(tmp_path, "merge.yaml", text), "--json"]) == 0  # radius 0.2 overrides
    assert json.loads(capsys.readouterr().out)["formula"]


def test_huge_coordinates_are_refused(tmp_path, capsys, scene_a):
    scene_a["regions"][0]["polygon"] = [[1e308, 1e308], [-1e308, 1e308], [-1e308, -1e308]]
    error = refused(["evaluate", write(tmp_path, "huge.json", json.dumps(scene_a))], capsys)
    assert error["where"] == "regions[0].polygon[0][0]" and error["limit"] == MAX_MAGNITUDE


def test_scenes_beyond_the_size_limits_are_refused(tmp_path, capsys, scene_a):
    box = {"movable": False, "box": {"center": [9.9, 9.9], "size": [0.01, 0.01]}}
    scene_a["bodies"] = [dict(box, name=f"b{i}") for i in range(MAX_BODIES + 1)]
    assert refused(["evaluate", write(tmp_path, "bodies.json", json.dumps(scene_a))], capsys)["where"] == "bodies"
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:  # a sparse file: refused by its size before it is read
        f.truncate(MAX_SCENE_FILE_BYTES + 1)
    assert refused(["evaluate", str(big)], capsys)["limit"] == MAX_SCENE_FILE_BYTES


def test_a_device_is_refused_not_read(capsys):
    error = refused(["evaluate", "/dev/zero"], capsys, "bad-scene")  # it was read to the limit
    assert error["where"] == "/dev/zero" and "is a device, not a regular file" in error["message"]


@pytest.mark.parametrize("text", ["[" * 100_000 + "]" * 100_000, '{"controls": ' + "9" * 5000 + "}", None],
                         ids=["nested", "digits", "endless"])
def test_plan_files_that_json_cannot_read_are_refused(tmp_path, capsys, text):
    plan = write(tmp_path, "trajectory.json", text) if text is not None else "/dev/zero"
    error = refused(["execute", SCENARIO_A, "--plan", plan, "--quiet"], capsys, "bad-input")
    assert error["where"] == "--plan"


@pytest.fixture
def fifo(tmp_path):
    """A FIFO that nothing writes to: opening it to read waited for a writer forever (issue 19)."""
    path = tmp_path / "f.json"
    os.mkfifo(path)
    return str(path)


@pytest.mark.parametrize("argv, where", [
    (["evaluate", "{fifo}"], "{fifo}"),
    (["plan", "{fifo}", "--quiet"], "{fifo}"),
    (["formulate", "{fifo}", "-o", "{out}"], "{fifo}"),
    (["bench", "{fifo}", "--runs", "1", "--out", "{out}"], "{fifo}"),
    (["execute", SCENARIO_A, "--plan", "{fifo}", "--quiet"], "--plan"),
    (["serve", "--port", "0", "--token-file", "{fifo}"], "--token-file"),
], ids=["evaluate", "plan", "formulate", "bench", "execute-plan", "serve-token-file"])
def test_every_file_the_command_line_reads_is_refused_when_it_is_a_fifo(fifo, tmp_path, argv, where):
    fill = {"fifo": fifo, "out": str(tmp_path / "out")}
    done = run(*[a.format(**fill) for a in argv], "--json", timeout=60)  # each hung forever
    assert done.returncode == 3 and "Traceback" not in done.stderr, done.stderr
    error = json.loads(done.stdout)["error"]
    assert error["where"] == where.format(**fill) and "is a FIFO, not a regular file" in error["message"]


def test_plan_files_of_more_steps_than_the_limit_are_refused_before_they_are_replayed(tmp_path, capsys):
    plan = {"scene": "scenario-a", "formula": "F p1", "controls": [[0.0, 0.0]], "steps": [10**12]}  # it replayed them
    error = refused(["execute", SCENARIO_A, "--plan", write(tmp_path, "long.json", json.dumps(plan)), "--quiet"], capsys)
    assert error["where"] == "--plan.steps" and error["limit"] == MAX_PLAN_STEPS


def test_names_longer_than_the_limit_are_refused(tmp_path, capsys, scene_a):
    scene_a["name"] = "a" * 300
    error = refused(["evaluate", write(tmp_path, "long.json", json.dumps(scene_a))], capsys)
    assert error["where"] == "name" and error["limit"] == MAX_NAME_LENGTH


@pytest.mark.parametrize("change, field", [
    (lambda s: s["robot"].update(start=[50.0, 50.0, 0.0]), "robot.start"),
    (lambda s: s["robot"].update(start=[3.1, 1.5, 0.0]), "robot.start"),  # inside wall r1-side
    (lambda s: s["bodies"][-1]["box"].update(center=[20.0, 20.0]), "bodies[15].box"),
    (lambda s: s["bodies"][-1]["box"].update(center=[9.9, 5.0]), "bodies[15].box"),  # across the edge
    (lambda s: s["robot"].update(start=[0.1, 1.0, 0.0]), "robot.start"),  # its disc across the edge
    (lambda s: s["robot"].update(start=[2.85, 1.5, 0.0]), "robot.start"),  # its disc in wall r1-side
])
def test_impossible_scenes_are_bad_input(tmp_path, capsys, scene_a, change, field):
    change(scene_a)
    assert refused(["evaluate", write(tmp_path, "wrong.json", json.dumps(scene_a))], capsys, "bad-scene")["where"] == field


def test_a_robot_may_touch_a_wall_and_the_edge(tmp_path, capsys, scene_a):
    scene_a["robot"].update(start=[2.8, 0.2, 0.0])  # radius 0.2: wall r1-side's face is at x = 3.0
    assert main(["evaluate", write(tmp_path, "touching.json", json.dumps(scene_a)), "--json"]) == 0
    assert "Traceback" not in capsys.readouterr().err


def test_scene_limits_are_counted_before_the_items_are_read(scene_a):
    scene_a["regions"] = [{"name": "p1", "polygon": "not even a list"}] * 1001
    with pytest.raises(LimitExceeded) as refusal:
        scene_from_dict(scene_a)
    assert refusal.value.where == "regions"


# --- options ----------------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [
    ["plan", SCENARIO_A, "--seed", "-1"],
    ["plan", SCENARIO_A, "--seed", str(2**31)],
    ["execute", SCENARIO_A, "--seed", "-1"],
    ["bench", SCENARIO_A, "--seed", "-1"],
    ["bench", SCENARIO_A, "--seed", str(2**31 - 5), "--runs", "10"]],  # run 9's seed past the limit
    ids=["plan", "plan-too-large", "execute", "bench", "bench-runs-past"])
def test_a_seed_out_of_range_is_refused(argv, capsys):
    assert refused(argv, capsys, "bad-input")["where"] == "--seed"


@pytest.mark.parametrize("argv, where, limit", [
    (["plan", SCENARIO_A, "--robustness", str(10**10)], "--robustness", MAX_ROBUSTNESS_WORLDS),
    (["bench", SCENARIO_A, "--runs", str(10**11)], "--runs", MAX_RUNS),  # it named --seed
    (["bench", "--generate", "rooms=100000000"], "--generate", MAX_REGIONS),  # built 10^8 rooms first
], ids=["robustness", "runs", "rooms"])
def test_counts_of_worlds_runs_and_rooms_beyond_the_limits_are_refused_at_once(argv, where, limit, capsys):
    error = refused(argv, capsys)
    assert error["where"] == where and error["limit"] == limit


@pytest.mark.parametrize("spec, fault", [("rooms=300", "nests deeper than 200"), ("flush=" + "9" * 70, "name")])
def test_generated_scenes_beyond_a_limit_are_refused_before_the_campaign(tmp_path, capsys, spec, fault):
    error = refused(["bench", "--generate", spec, "--runs", "1", "--out", str(tmp_path / "out")], capsys, "bad-input")
    assert error["where"] == "--generate" and fault in error["message"]
    assert not (tmp_path / "out").exists()  # no run was started to crash on it


@pytest.mark.parametrize("option, value", [
    ("--time-limit", "inf"), ("--time-limit", "1e308"), ("--grace", "nan"), ("--grace", "-1"),
    ("--memory-limit", "-1"), ("--memory-limit", "1e300"), ("--scheduler", "no-port"),
])  # tracebacks (inf, nan, 1e308 past a timeout's range, the address), or runs all crashed and exit 0
def test_bench_options_that_cannot_bound_a_run_are_refused(tmp_path, capsys, option, value):
    argv = ["bench", SCENARIO_A, "--runs", "1", "--out", str(tmp_path / "out"), option, value]
    assert refused(argv, capsys, "bad-input")["where"] == option


def run(*argv, timeout=120):
    return subprocess.run([str(ONTOPLAN), *argv], capture_output=True, text=True, timeout=timeout)


def test_a_reader_that_stops_reading_gets_no_traceback():
    props = ",".join(f"r{i}" for i in range(300))  # an answer of 600 KB, more than a pipe holds
    argv = [str(ONTOPLAN), "automaton", "--formula", " & ".join(f"F p{i}" for i in range(7)), "--props", props, "--json"]
    with subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as done:
        assert done.stdout.read(10) == b'{"formula"'
        done.stdout.close()  # as `| head -c 10` does: the rest was a BrokenPipeError's traceback
        err = done.stderr.read().decode()
        assert done.wait(timeout=60) == 0 and "Traceback" not in err, err


def test_serve_refuses_a_host_it_cannot_bind_without_a_traceback():
    done = run("serve", "--host", "bad host!", "--port", "0", "--json")
    assert done.returncode == 3 and "Traceback" not in done.stderr
    assert json.loads(done.stdout)["error"]["where"] == "--host"
    done = run("serve", "--threads", "0", "--json")
    assert done.returncode == 3 and json.loads(done.stdout)["error"]["where"] == "--threads"
    for option in ("--threads", "--plan-workers", "--plan-queue"):  # 10^8 threads were started
        done = run("serve", "--port", "0", option, str(10**8), "--json", timeout=20)
        assert done.returncode == 3 and json.loads(done.stdout)["error"]["where"] == option
    done = run("serve", "--port", "0", "--token-file", "/dev/zero", "--json", timeout=20)  # read without end
    assert done.returncode == 3 and json.loads(done.stdout)["error"]["where"] == "--token-file"


def test_owl_files_nested_deeper_than_the_limit_are_refused_before_rdflib_reads_them(tmp_path, capsys):
    owl = tmp_path / "deep.owl"  # rdflib took 10 s over these 10^5 levels to find no scene in them
    owl.write_text('<?xml version="1.0"?>\n<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">'
                   + "<a>" * 100_000 + "</a>" * 100_000 + "</rdf:RDF>")
    error = refused(["evaluate", str(owl)], capsys)
    assert error["where"] == str(owl) and error["limit"] == MAX_DOCUMENT_DEPTH


def test_an_owl_file_behind_a_byte_order_mark_is_read_as_owl(tmp_path, capsys):
    owl = tmp_path / "scene.owl"
    assert main(["formulate", SCENARIO_A, "-o", str(owl), "--json"]) == 0
    owl.write_text("\ufeff" + owl.read_text())  # it was taken for YAML: "not valid YAML/JSON"
    capsys.readouterr()
    assert main(["evaluate", str(owl), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["simplified"] == "F (p1 & F (p2 & F p4))"


@pytest.mark.parametrize("in_the_way", ["ontoplan.owl", "catalog-v001.xml", "scene.owl"])
def test_formulate_writes_nothing_when_one_of_its_files_cannot_be_written(tmp_path, capsys, in_the_way):
    (tmp_path / in_the_way).mkdir()  # scene.owl was written before the copy of the ontology failed
    error = refused(["formulate", SCENARIO_A, "-o", str(tmp_path / "scene.owl")], capsys, "bad-input")
    assert in_the_way in error["message"] and error["where"] == str(tmp_path / "scene.owl")
    assert [p.name for p in tmp_path.iterdir()] == [in_the_way]


def test_an_owl_file_with_a_word_for_a_number_gives_no_traceback(tmp_path):
    owl = tmp_path / "scene.owl"
    assert run("formulate", SCENARIO_A, "-o", str(owl)).returncode == 0
    text = owl.read_text()
    owl.write_text(text.replace('#double">10.0</op:maxForce>', '#double">heavy</op:maxForce>', 1))
    done = run("evaluate", str(owl))
    assert done.returncode == 3 and "Traceback" not in done.stderr
    assert "op:maxForce is not a number: 'heavy'" in done.stderr


@pytest.mark.parametrize("url", ["http://127.0.0.1:99999", "http://localhost:abc", "http://[::1"])
def test_a_knowledge_service_url_that_urllib_cannot_split_is_bad_input(url, capsys):
    error = refused(["plan", SCENARIO_A, "--kb-url", url, "--quiet"], capsys, "bad-input")
    assert error["where"] == "--kb-url" and url in error["message"]


@pytest.mark.parametrize("value", ["abc", "-5", "nan", "inf"])
def test_a_knowledge_service_timeout_that_is_not_seconds_is_named(value, capsys, monkeypatch):
    monkeypatch.setenv("ONTOPLAN_KB_TIMEOUT", value)  # float() and the socket raised tracebacks
    error = refused(["plan", SCENARIO_A, "--kb-url", "http://127.0.0.1:9", "--quiet"], capsys, "bad-input")
    assert error["where"] == "ONTOPLAN_KB_TIMEOUT" and repr(value) in error["message"]


@pytest.mark.parametrize("command", ["plan", "bench"])
def test_an_output_directory_where_a_file_is_is_refused_before_any_work(tmp_path, capsys, command):
    a_file = tmp_path / "a-file"
    a_file.write_text("kept")
    for out in (a_file, a_file / "below"):
        argv = [command, SCENARIO_A, "--out", str(out), "--time-limit", "1"]
        error = refused([*argv, "--quiet"] if command == "plan" else [*argv, "--runs", "1"], capsys, "bad-input")
        assert error["where"] == "--out" and "is not a directory" in error["message"]
    assert a_file.read_text() == "kept" and sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


@pytest.mark.parametrize("in_the_way", ["trajectory.json", "plan.gif"])
def test_plan_refuses_an_output_file_that_is_a_directory_before_planning(tmp_path, capsys, in_the_way):
    (tmp_path / in_the_way).mkdir()  # found after the plan, with trajectory.json and plan.png written
    error = refused(["plan", SCENARIO_A, "--out", str(tmp_path), "--quiet"], capsys, "bad-input")
    assert error["where"] == "--out" and in_the_way in error["message"]
    assert [p.name for p in tmp_path.iterdir()] == [in_the_way]


def test_plan_refuses_an_output_file_that_is_a_symbolic_link_before_planning(tmp_path, capsys):
    victim = tmp_path / "victim.json"
    victim.write_text("kept")
    out = tmp_path / "out"
    out.mkdir()
    (out / "trajectory.json").symlink_to(victim)  # the plan was written into the victim
    error = refused(["plan", SCENARIO_A, "--out", str(out), "--quiet"], capsys, "bad-input")
    assert error["where"] == "--out" and "symbolic link" in error["message"]
    assert victim.read_text() == "kept" and [p.name for p in out.iterdir()] == ["trajectory.json"]


def test_serve_refuses_a_data_directory_it_cannot_make_without_a_traceback(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("kept")
    for data_dir in (a_file, a_file / "below"):
        done = run("serve", "--port", "0", "--data-dir", str(data_dir), "--json")
        assert done.returncode == 3 and "Traceback" not in done.stderr
        assert json.loads(done.stdout)["error"]["where"] == "--data-dir"
    assert a_file.read_text() == "kept"


# --- formulate's files (issue 19) ---------------------------------------------------------------


@pytest.mark.parametrize("link", ["ontoplan.owl", "catalog-v001.xml", "scene.owl"])
def test_formulate_never_writes_through_a_symbolic_link(tmp_path, capsys, link):
    victim = tmp_path / "victim.txt"
    victim.write_text("a file of the user's\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / link).symlink_to(victim)  # the file the link points to was overwritten
    argv = ["formulate", SCENARIO_A, "-o", str(out / "scene.owl"), "--json"]
    if link == "ontoplan.owl":  # not the project's ontology: refused unless asked
        error = refused(argv[:-1], capsys, "bad-input")
        assert "--force" in error["message"] and (out / link).is_symlink()
        argv.append("--force")
    assert main(argv) == 0, capsys.readouterr()
    assert victim.read_text() == "a file of the user's\n"
    assert not (out / link).is_symlink() and (out / link).is_file()
    assert load_scene(str(out / "scene.owl")).name == "scenario-a"
    assert (out / "ontoplan.owl").read_bytes() == ONTOLOGY_FILE.read_bytes()


def test_formulate_keeps_an_edited_ontology_unless_forced(tmp_path):
    out = tmp_path / "scene.owl"
    assert run("formulate", SCENARIO_A, "-o", str(out)).returncode == 0
    ontology = tmp_path / "ontoplan.owl"
    edited = ontology.read_text().replace("</rdf:RDF>", "<!-- my edit -->\n</rdf:RDF>")
    ontology.write_text(edited)  # it was replaced without a word
    done = run("formulate", SCENARIO_A, "-o", str(out), "--json")
    assert done.returncode == 3 and json.loads(done.stdout)["error"]["where"] == str(out)
    assert "not the project's ontology" in done.stderr and ontology.read_text() == edited
    assert run("formulate", SCENARIO_A, "-o", str(out), "--force").returncode == 0
    assert ontology.read_bytes() == ONTOLOGY_FILE.read_bytes()
    again = run("formulate", SCENARIO_A, "-o", str(tmp_path / "other.owl"))  # the project's own copy
    assert again.returncode == 0 and "other.owl" in again.stdout


# --- names (issue 19) -------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".json", ".yaml", ".owl"])
@pytest.mark.parametrize("field", ["name", "bodies[15].name", "regions[0].name"])
def test_names_ending_in_a_newline_are_refused_in_every_scene_format(tmp_path, scene_a, suffix, field):
    from kb.rdfxml_writer import scene_to_owl

    if field == "name":
        scene_a["name"] += "\n"
    elif field.startswith("bodies"):
        scene_a["bodies"][15]["name"] += "\n"  # a traceback (the rule base's JSON), exit 1
    else:
        scene_a["regions"][0]["name"] += "\n"
    if suffix == ".owl":  # the newline as a character reference in the literal or the IRI
        clean = {**scene_a, "name": "scenario-a", "bodies": [dict(b, name=b["name"].strip()) for b in scene_a["bodies"]],
                 "regions": [dict(r, name=r["name"].strip()) for r in scene_a["regions"]]}
        text = scene_to_owl(scene_from_dict(clean))
        text = {"name": text.replace(">scenario-a</op:sceneName>", ">scenario-a&#10;</op:sceneName>"),
                "bodies[15].name": text.replace("#box-1\"", "#box-1%0A\""),
                "regions[0].name": text.replace("#p1\"", "#p1%0A\"")}[field]
    else:
        text = json.dumps(scene_a) if suffix == ".json" else yaml.safe_dump(scene_a)
    done = run("evaluate", write(tmp_path, f"scene{suffix}", text), "--json")
    assert done.returncode == 3 and "Traceback" not in done.stderr, done.stderr
    error = json.loads(done.stdout)["error"]
    assert "expected a name matching" in error["message"]
    if suffix == ".owl" and field != "name":  # the individual is named, its list position its own
        assert f"individual {'box-1' if 'bodies' in field else 'p1'}%0A (" in error["where"]
    else:
        assert error["where"].endswith(field)


@pytest.mark.parametrize("argv, where", [
    (["automaton", "--formula", "F p1", "--props", "p2,p\n3"], "--props item 2"),  # items are stripped
    (["check-trace", "--formula", "F p1", "--trace", "p1,p1\nx"], "--trace item 2"),
    (["evaluate", SCENARIO_A, "--formula", "F p1\x01"], "position 4"),
])
def test_letters_and_propositions_of_the_command_line_are_whole_names(capsys, argv, where):
    error = refused(argv, capsys, "bad-formula" if argv[0] == "evaluate" else "bad-input")
    assert error["where"] == where


@pytest.mark.parametrize("in_the_way", ["catalog-v001.xml", "ontoplan.owl"])
def test_formulate_reads_back_no_fifo_it_finds_beside_the_scene(tmp_path, capsys, in_the_way):
    os.mkfifo(tmp_path / in_the_way)  # the old catalog's entries were read from it: a hang
    out = str(tmp_path / "scene.owl")
    error = refused(["formulate", SCENARIO_A, "-o", out], capsys, "bad-input")
    assert error["where"] == out and "is a FIFO" in error["message"] and "--force" in error["message"]
    assert main(["formulate", SCENARIO_A, "-o", out, "--force", "--json"]) == 0
    assert (tmp_path / in_the_way).is_file()
