"""The web page at `/` in a real headless Chromium (Debian's chromium and chromium-driver, which
`make install` installs, driven by selenium) against a real `ontoplan serve` on a loopback port.

The steps of issue 13: upload scenario A and see p3 nonvalid (`enclosed`) and the classes and
mRegions of its boxes; upload errors shown as the service gives them; a bad formula's error at
its position; the simplified ψ and its automaton; a dragged box changing its mRegions; pan and
zoom; a plan job's live progress and its cancellation; a finished plan played back, with its
trace through the automaton and `certified`; a plan executed in sampled worlds, listed world by
world; the page at a phone's width. What the page shows is compared with
what the same service answers a REST client. Every test ends with no console errors. A
screenshot of each step is left in out/page-screenshots/ (not committed).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
import requests
import yaml
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains, ScrollOrigin
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

from conftest import ServerProcess
from kb.paths import ROOT, SCENES
from planner_backend.bench.scenegen import family_scene
from test_push_system import push_scene

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
SCREENSHOTS = ROOT / "out" / "page-screenshots"
#: Flags Chromium needs on a machine without a display, a sandbox or a network beyond loopback.
CHROMIUM_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--disable-quic", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--disable-extensions")
DESKTOP = {"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": False}
PHONE = {"width": 390, "height": 844, "deviceScaleFactor": 1, "mobile": True}


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    """A service of its own, with no scenes at first."""
    with ServerProcess(tmp_path_factory.mktemp("page-serve")) as proc:
        yield proc


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", DESKTOP)
    yield driver
    driver.quit()


@pytest.fixture
def page(browser, service, request):
    """The browser, checked after the test for console errors: any error but the 4xx answers
    of the API that the page shows as problems (a bad formula is a 422, on purpose)."""
    browser.get_log("browser")  # what earlier tests left
    yield browser
    errors = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE" or (
        entry["level"] == "WARNING" and entry["source"] in ("javascript", "console-api"))]
    expected = re.compile(rf"^{re.escape(service.url)}/v1/\S+ - Failed to load resource: the server "
                          r"responded with a status of 4\d\d")
    unexpected = [e for e in errors if not (e["source"] == "network" and expected.match(e["message"]))]
    assert not unexpected, f"console errors in {request.node.name}: {unexpected}"


@pytest.fixture(scope="module")
def scenario_a(service):
    """Scenario A stored (the first test uploads it through the page; this makes sure)."""
    text = (SCENES / "scenario-a.yaml").read_text()
    r = requests.post(f"{service.url}/v1/scenes", data=text, timeout=30,
                      headers={**service.headers, "Content-Type": "application/yaml"})
    assert r.status_code in (200, 201), r.text
    return yaml.safe_load(text)


def shot(driver, name: str) -> Path:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    assert driver.save_screenshot(str(path))
    return path


def wait(driver, condition, timeout=30, message=""):
    """`condition(driver)`'s first truthy value, polled every 0.1 s."""
    return WebDriverWait(driver, timeout, poll_frequency=0.1).until(condition, message)


def by_css(driver, selector):
    return driver.find_element(By.CSS_SELECTOR, selector)


def text_of(driver, element_id) -> str:
    return driver.find_element(By.ID, element_id).text


def open_page(driver, service, query=""):
    driver.get(f"{service.url}/{query}")
    wait(driver, lambda d: "connecting" not in text_of(d, "health"), message="no /health answer shown")
    field = driver.find_element(By.ID, "token")
    field.clear()
    field.send_keys(service.token)


def open_scene(driver, service, scene_id):
    """The deep link `/?scene=ID`, and the drawing and knowledge of that scene shown."""
    open_page(driver, service, f"?scene={scene_id}")
    wait(driver, lambda d: text_of(d, "scene-name") == scene_id, message=f"{scene_id} not opened")
    wait(driver, lambda d: d.find_elements(By.CSS_SELECTOR, "#workspace polygon.mregion"))


def to_screen(driver, x, y) -> tuple[float, float]:
    """Where the world point (x, y) of the drawing is in the viewport (CSS pixels)."""
    return tuple(driver.execute_script(
        "const p = new DOMPoint(arguments[0], -arguments[1])"
        ".matrixTransform(document.getElementById('workspace').getScreenCTM());"
        "return [p.x, p.y];", x, y))


def drag(driver, start, end, steps=8):
    """Press at world point `start`, move to `end` in `steps`, release (real pointer events)."""
    actions = ActionBuilder(driver)
    (x0, y0), (x1, y1) = to_screen(driver, *start), to_screen(driver, *end)
    actions.pointer_action.move_to_location(round(x0), round(y0)).pointer_down()
    for i in range(1, steps + 1):
        actions.pointer_action.move_to_location(round(x0 + (x1 - x0) * i / steps), round(y0 + (y1 - y0) * i / steps))
    actions.pointer_action.pointer_up()
    actions.perform()


def hover(driver, x, y):
    actions = ActionBuilder(driver)
    actions.pointer_action.move_to_location(*map(round, to_screen(driver, x, y)))
    actions.perform()


def mregion(driver, body, direction):
    return by_css(driver, f'#workspace polygon.mregion[data-body="{body}"][data-direction="{direction}"]')


def translation(element) -> tuple[float, float]:
    """The world position drawn by an element's `translate(x -y)`."""
    x, y = map(float, re.match(r"translate\(([-\d.e]+) ([-\d.e]+)\)", element.get_attribute("transform")).groups())
    return x, -y


def evaluate(service, scene_id, formula=None):
    body = {"scene_id": scene_id, **({"formula": formula} if formula else {})}
    return requests.post(f"{service.url}/v1/evaluate", json=body, timeout=30)


def test_upload_scenario_a_shows_its_knowledge(page, service):
    open_page(page, service)
    health = requests.get(f"{service.url}/health", timeout=10).json()
    assert health["swi_prolog"] in text_of(page, "health") and "need the token" in text_of(page, "health")
    assert "no scenes stored yet" in text_of(page, "scene-list")
    page.find_element(By.ID, "scene-file").send_keys(str(SCENES / "scenario-a.yaml"))
    page.find_element(By.ID, "upload").click()
    wait(page, lambda d: text_of(d, "scene-name") == "scenario-a", message="the upload did not open scenario-a")
    assert "?scene=scenario-a" in page.current_url
    wait(page, lambda d: by_css(d, '#workspace g[data-body="box-1"]').get_attribute("data-class"))
    assert by_css(page, '#scene-list a[aria-current="page"]').text == "scenario-a"

    # p3's room is closed by fixed walls: nonvalid, reason enclosed, on the drawing and in the list
    p3 = by_css(page, '#workspace polygon[data-region="p3"]')
    assert "nonvalid" in p3.get_attribute("class") and p3.get_attribute("data-reason") == "enclosed"
    assert by_css(page, '#workspace text[data-region-label="p3"] .reason').text == "✕ enclosed"
    assert "enclosed" in by_css(page, '#nonvalid-list li[data-region="p3"]').text
    for other in ("p1", "p2", "p4"):
        assert "nonvalid" not in by_css(page, f'#workspace polygon[data-region="{other}"]').get_attribute("class")

    # classes and mRegions as the service gives them to any client
    knowledge = evaluate(service, "scenario-a").json()["bodies"]
    assert knowledge["box-1"]["class"] == "ConstraintOrientedMovableBody"
    for name in ("box-1", "box-2", "box-3"):
        assert by_css(page, f'#workspace g[data-body="{name}"]').get_attribute("data-class") == knowledge[name]["class"]
        assert by_css(page, f'#body-table tr[data-body="{name}"] .class-name').text == knowledge[name]["class"]
        drawn = page.find_elements(By.CSS_SELECTOR, f'#workspace polygon.mregion[data-body="{name}"]')
        assert [(m.get_attribute("data-direction"), m.get_attribute("data-active")) for m in drawn] == [
            (m["direction"], str(m["active"]).lower()) for m in knowledge[name]["mregions"]]
    occupied = mregion(page, "box-1", "+x")
    assert occupied.get_attribute("data-reason") == "occupied" and occupied.get_attribute("data-by") == "r1-channel-left"

    # at 1280×800 the whole drawing is in view beside the controls
    drawing = page.find_element(By.ID, "workspace").rect
    assert drawing["x"] >= page.find_element(By.ID, "controls").rect["width"]
    assert drawing["x"] + drawing["width"] <= DESKTOP["width"] and drawing["y"] + drawing["height"] <= DESKTOP["height"]

    # the occupant is named on hover: a point of box-1's +x mRegion beside the channel wall
    hover(page, 0.85, 3.5)
    wait(page, lambda d: "occupied by r1-channel-left" in text_of(d, "inspector"), message=text_of(page, "inspector"))
    shot(page, "01-scenario-a-uploaded")

    # the OWL for Protégé is the service's own download
    link = page.find_element(By.ID, "owl-download")
    owl = requests.get(link.get_attribute("href"), timeout=30)
    assert owl.headers["Content-Type"].startswith("application/rdf+xml") and "scenario-a" in owl.text
    assert link.get_attribute("download") == "scenario-a.owl"


def test_upload_errors_are_shown_as_the_service_gives_them(page, service, scenario_a, tmp_path):
    open_page(page, service)
    wait(page, lambda d: d.find_elements(By.CSS_SELECTOR, '#scene-list a[data-scene="scenario-a"]'))
    index = next(i for i, b in enumerate(scenario_a["bodies"]) if b["name"] == "box-1")
    bad = dict(scenario_a, name="bad-mass", bodies=[dict(b, mass=-1.0) if i == index else b
                                                     for i, b in enumerate(scenario_a["bodies"])])
    cases = [(tmp_path / "bad-mass.yaml", yaml.safe_dump(bad), "application/yaml")]
    owl = requests.get(f"{service.url}/v1/scenes/scenario-a/ontology", timeout=30).text
    line = next(n for n, text in enumerate(owl.splitlines(), 1) if "<op:gravity" in text)
    cases.append((tmp_path / "broken.owl", owl.replace("<op:gravity", "<op:gravity <", 1), "application/rdf+xml"))
    answers = []
    for path, text, media_type in cases:
        path.write_text(text)
        answer = requests.post(f"{service.url}/v1/scenes", data=text.encode(), timeout=30,
                               headers={**service.headers, "Content-Type": media_type}).json()
        answers.append(answer)
        page.find_element(By.ID, "scene-file").send_keys(str(path))
        page.find_element(By.ID, "upload").click()
        box = page.find_element(By.ID, "scene-problem")
        wait(page, lambda d: box.is_displayed() and answer["detail"] in box.text,
             message=f"{box.text!r} does not say {answer['detail']!r}")
        assert by_css(page, "#scene-problem .field").text == answer["field"]
        shot(page, f"02-upload-error-{path.suffix[1:]}")
    assert answers[0]["field"] == f"bodies[{index}].mass"
    assert answers[1]["field"] == "body" and f"line {line}," in answers[1]["detail"]
    assert [a.text for a in page.find_elements(By.CSS_SELECTOR, "#scene-list a")] == ["scenario-a"]


def test_bad_formula_shows_its_position_then_psi_and_its_automaton(page, service, scenario_a):
    open_scene(page, service, "scenario-a")
    formula = page.find_element(By.ID, "formula")
    wait(page, lambda d: text_of(d, "psi") == "F (p1 & F (p2 & F p4))")
    formula.send_keys(Keys.CONTROL, "a")
    formula.send_keys("F (p1 &) | p2")
    answer = evaluate(service, "scenario-a", "F (p1 &) | p2").json()
    assert answer["position"] == 7
    mark = wait(page, lambda d: (m := d.find_elements(By.CSS_SELECTOR, "#formula-echo mark.at-fault")) and m[0])
    assert mark.text == ")" and by_css(page, "#formula-echo .before").text == "F (p1 &"
    assert answer["detail"] in text_of(page, "formula-problem")
    assert formula.get_attribute("aria-invalid") == "true"
    shot(page, "03-formula-error")

    formula.send_keys(Keys.CONTROL, "a")
    formula.send_keys("F p1 | (F p2 & F p3)")  # the paper's example: p3 is nonvalid
    wait(page, lambda d: text_of(d, "psi") == "F p1", message=text_of(page, "psi"))
    assert not page.find_element(By.ID, "formula-problem").is_displayed()
    automaton = requests.post(f"{service.url}/v1/automaton", timeout=30,
                              json={"formula": "F p1", "props": ["p1", "p2", "p3", "p4"]}).json()
    rows = page.find_elements(By.CSS_SELECTOR, "#automaton-states tr")
    assert len(rows) == automaton["states"] >= 2
    assert [int(r.get_attribute("data-state")) for r in rows if r.get_attribute("data-accepting") == "true"] == automaton["accepting"]
    assert "accepting" in rows[automaton["accepting"][0]].text
    shot(page, "04-formula-simplified")


def test_a_stored_scene_whose_task_cannot_be_evaluated_still_opens(page, service, scenario_a):
    """A record stored before the service refused such tasks (issue 19): nothing was drawn and
    the formula field stayed disabled. Now the scene opens, its task's error in the task panel."""
    record = {"id": "badf", "revision": 1, "source": "json", "owl": None,
              "scene": dict(scenario_a, name="badf", formula="F zz9")}
    (service.data_dir / "scenes" / "badf.json").write_text(json.dumps(record))
    try:
        open_scene(page, service, "badf")
        wait(page, lambda d: "unknown proposition 'zz9'" in text_of(d, "formula-problem"))
        formula = page.find_element(By.ID, "formula")
        assert formula.is_enabled() and formula.get_attribute("value") == "F zz9"
        formula.send_keys(Keys.CONTROL, "a")
        formula.send_keys("F p1")
        wait(page, lambda d: text_of(d, "psi") == "F p1", message=text_of(page, "psi"))
        shot(page, "04b-stored-task-refused")
    finally:
        (service.data_dir / "scenes" / "badf.json").unlink()


def test_dragging_box_1_into_the_room_activates_its_x_mregions(page, service, scenario_a):
    open_scene(page, service, "scenario-a")
    assert mregion(page, "box-1", "+x").get_attribute("data-active") == "false"
    box = by_css(page, '#workspace g[data-body="box-1"]')
    assert box.get_attribute("data-class") == "ConstraintOrientedMovableBody"
    drag(page, (1.5, 3.5), (1.5, 1.8))  # out of its channel, into the open room 1
    wait(page, lambda d: box.get_attribute("data-class") == "FreelyMovableBody", message=box.get_attribute("data-class"))
    wait(page, lambda d: mregion(d, "box-1", "+x").get_attribute("data-active") == "true")
    assert mregion(page, "box-1", "-x").get_attribute("data-active") == "true"
    x, y = translation(box)
    assert abs(x - 1.5) < 0.05 and abs(y - 1.8) < 0.05
    change = by_css(page, '#change-list li[data-body="box-1"]').text
    assert "ConstraintOrientedMovableBody → FreelyMovableBody" in change and "activated +x -x" in change
    assert "box-1 at (1.5" in text_of(page, "kappa-state")
    shot(page, "05-box-1-dragged")

    # the same with the keyboard: box-1 focused, 17 steps of 0.1 m up take it back into the channel
    box.send_keys(*[Keys.ARROW_UP] * 17)
    wait(page, lambda d: box.get_attribute("data-class") == "ConstraintOrientedMovableBody")
    wait(page, lambda d: mregion(d, "box-1", "+x").get_attribute("data-active") == "false")
    page.find_element(By.ID, "probe-reset").click()
    wait(page, lambda d: "the scene's start" in text_of(d, "kappa-state"))
    assert translation(box) == pytest.approx((1.5, 3.5))


def test_the_drawing_pans_and_zooms(page, service, scenario_a):
    open_scene(page, service, "scenario-a")
    svg = page.find_element(By.ID, "workspace")

    def view_box():
        return [float(v) for v in svg.get_dom_attribute("viewBox").split()]

    fitted = view_box()
    svg.send_keys("+")  # the drawing focused: + zooms in by a quarter about the centre
    zoomed = view_box()
    assert zoomed[2] == pytest.approx(fitted[2] / 1.25) and zoomed[3] == pytest.approx(fitted[3] / 1.25)
    assert zoomed[0] + zoomed[2] / 2 == pytest.approx(fitted[0] + fitted[2] / 2)
    ActionChains(page).scroll_from_origin(ScrollOrigin.from_element(svg), 0, 300).perform()
    wait(page, lambda d: view_box()[2] > zoomed[2] * 1.2, message="the wheel did not zoom out")
    before = view_box()
    drag(page, (5.0, 6.5), (4.0, 6.5))  # the empty hall: dragging it moves the view, 1 m to the right
    after = view_box()
    assert after[0] == pytest.approx(before[0] + 1.0, abs=0.05) and after[2:] == before[2:]
    assert "the scene's start" in text_of(page, "kappa-state")  # nothing was moved
    page.find_element(By.ID, "zoom-fit").click()
    assert view_box() == pytest.approx(fitted)


def test_plan_progress_is_live_and_a_job_can_be_cancelled(page, service):
    # A job that lasts: the simple planner (no knowledge) on a box flush against a wall across
    # a door spends tens of seconds where the knowledge-guided one needs about one.
    doc = family_scene("flush", 1)
    r = requests.post(f"{service.url}/v1/scenes", json=doc, timeout=30, headers=service.headers)
    assert r.status_code in (200, 201), r.text
    open_scene(page, service, doc["name"])
    for field, value in (("seed", "1"), ("time-limit", "300")):
        element = page.find_element(By.ID, field)
        element.clear()
        element.send_keys(value)
    knowledge = page.find_element(By.ID, "knowledge")
    if knowledge.is_selected():
        knowledge.click()
    page.find_element(By.ID, "plan-start").click()
    status = page.find_element(By.ID, "plan-status")
    wait(page, lambda d: status.get_attribute("data-status") == "running", timeout=60)
    wait(page, lambda d: text_of(d, "plan-tree").isdigit() and int(text_of(d, "plan-tree")) > 0, timeout=90,
         message="no progress shown")
    assert re.fullmatch(r"[\d.]+ s", text_of(page, "plan-elapsed"))
    job_id = status.text.split(":")[0]
    job = requests.get(f"{service.url}/v1/plans/{job_id}", timeout=10).json()
    assert job["status"] == "running" and job["request"]["seed"] == 1 and job["request"]["time_limit"] == 300
    assert job["request"]["knowledge"] is False
    assert text_of(page, "plan-distance") != "—" and "∅" in text_of(page, "plan-lead")
    shot(page, "06-plan-progress")
    page.find_element(By.ID, "plan-cancel").click()
    wait(page, lambda d: status.get_attribute("data-status") == "cancelled", timeout=30)
    assert requests.get(f"{service.url}/v1/plans/{job_id}", timeout=10).json()["status"] == "cancelled"
    assert page.find_element(By.ID, "plan-start").is_enabled()


def test_a_finished_plan_is_played_back_with_its_trace_and_certified(page, service, tmp_path):
    doc = push_scene().to_dict()
    path = tmp_path / "push-test.json"
    path.write_text(json.dumps(doc))
    open_page(page, service)
    page.find_element(By.ID, "scene-file").send_keys(str(path))
    page.find_element(By.ID, "upload").click()
    wait(page, lambda d: text_of(d, "scene-name") == doc["name"])
    wait(page, lambda d: text_of(d, "psi") == "F (p1 & F p2)")
    page.find_element(By.ID, "seed").clear()
    page.find_element(By.ID, "seed").send_keys("3")
    page.find_element(By.ID, "time-limit").clear()
    page.find_element(By.ID, "time-limit").send_keys("30")
    page.find_element(By.ID, "plan-start").click()
    status = page.find_element(By.ID, "plan-status")
    wait(page, lambda d: status.get_attribute("data-status") in ("done", "failed"), timeout=240)
    job = requests.get(f"{service.url}/v1/plans/{status.text.split(':')[0]}", timeout=10).json()
    assert job["status"] == "done", job
    plan = job["plan"]
    assert plan["solved"] and plan["certified"] and plan["pushes"] > 0
    assert page.find_element(By.ID, "plan-certified").get_attribute("data-certified") == "true"
    assert text_of(page, "plan-certified").startswith("yes") and text_of(page, "plan-pushes") == str(plan["pushes"])

    # the trace, with the state of ψ's automaton after each letter, as the service runs it
    wait(page, lambda d: d.find_elements(By.CSS_SELECTOR, "#plan-trace li"))
    run = requests.post(f"{service.url}/v1/automaton", timeout=30, json={
        "formula": plan["simplified"], "props": ["p1", "p2"], "trace": plan["trace"]}).json()
    letters = page.find_elements(By.CSS_SELECTOR, "#plan-trace li")
    assert [li.get_attribute("data-letter") for li in letters] == plan["trace"]
    assert [int(li.get_attribute("data-state")) for li in letters] == run["run"]
    assert letters[-1].get_attribute("data-accepting") == "true" and run["accepted"]

    # the trajectory played back on the drawing: the slider spans it, pushes are marked
    trajectory = requests.get(f"{service.url}{plan['trajectory']}", timeout=30).json()
    frame = wait(page, lambda d: (f := d.find_element(By.ID, "frame")).is_displayed() and f)
    assert int(frame.get_attribute("max")) == len(trajectory["robot"]) - 1
    assert int(by_css(page, "#workspace .layer-path").get_attribute("data-push-runs")) >= 1
    page.find_element(By.ID, "speed").send_keys("16")
    page.find_element(By.ID, "play").click()
    wait(page, lambda d: int(frame.get_attribute("value")) > 0, message="playback did not advance")
    page.find_element(By.ID, "play").click()  # pause
    frame.send_keys(Keys.END)
    robot, box = by_css(page, "#workspace .robot"), by_css(page, '#workspace g[data-body="box-1"]')
    wait(page, lambda d: int(frame.get_attribute("value")) == len(trajectory["robot"]) - 1)
    assert translation(robot) == pytest.approx(tuple(trajectory["robot"][-1][:2]), abs=1e-6)
    last = trajectory["bodies"]["box-1"][-1]
    assert translation(box) == pytest.approx(tuple(last[:2]), abs=1e-6)
    assert math.dist(last[:2], doc["bodies"][1]["box"]["center"]) > 0.1  # box-1 was pushed off p1
    shot(page, "07-plan-played-back")

    links = page.find_elements(By.CSS_SELECTOR, "#plan-downloads a")
    assert [a.get_attribute("download") for a in links] == ["plan.png", "plan.gif", "trajectory.json"]
    for link, media_type in zip(links, ("image/png", "image/gif", "application/json")):
        download = requests.get(link.get_attribute("href"), timeout=30)
        assert download.status_code == 200 and download.headers["Content-Type"].startswith(media_type)


def test_the_page_fits_a_phone(page, service, scenario_a):
    page.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", PHONE)
    try:
        open_scene(page, service, "scenario-a")
        width = page.execute_script("return window.innerWidth")
        assert width == PHONE["width"]
        beyond = page.execute_script(
            "return [...document.querySelectorAll('body *')].filter(e => e.getClientRects().length"
            " && e.getBoundingClientRect().right > innerWidth + 0.5)"
            ".map(e => e.tagName + '#' + e.id + '.' + e.getAttribute('class'))")
        assert not beyond, f"wider than the phone: {beyond}"
        svg = page.find_element(By.ID, "workspace").rect
        assert svg["x"] >= 0 and svg["x"] + svg["width"] <= width and svg["height"] > 200
        assert page.find_element(By.ID, "formula").rect["width"] <= width
        shot(page, "08-phone")
    finally:
        page.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", DESKTOP)


def test_a_plan_executed_in_sampled_worlds_is_listed_world_by_world(page, service):
    """`worlds` on the plan form: the job executes the plan in that many true worlds, and the page
    lists what the service's `execution` says, world by world."""
    doc = push_scene().to_dict()
    requests.put(f"{service.url}/v1/scenes/{doc['name']}", json=doc, headers=service.headers,
                 timeout=30).raise_for_status()
    open_scene(page, service, doc["name"])
    for field, value in (("seed", "2"), ("time-limit", "30"), ("worlds", "2"), ("model-error", "10"),
                         ("pose-error", "2")):
        page.find_element(By.ID, field).clear()
        page.find_element(By.ID, field).send_keys(value)
    page.find_element(By.ID, "plan-start").click()
    status = page.find_element(By.ID, "plan-status")
    wait(page, lambda d: status.get_attribute("data-status") in ("done", "failed"), timeout=240)
    job = requests.get(f"{service.url}/v1/plans/{status.text.split(':')[0]}", timeout=10).json()
    assert job["status"] == "done", job
    assert job["request"]["worlds"] == 2 and job["request"]["model_error"] == 0.1
    execution = job["plan"]["execution"]
    assert execution["model_error"] == {"mass": 0.1, "friction": 0.1, "pose": 0.02, "actuation": 0.1}
    wait(page, lambda d: d.find_element(By.ID, "plan-execution").is_displayed())
    assert text_of(page, "exec-closed") == f"{execution['succeeded']}/2 worlds succeeded"
    assert text_of(page, "exec-open").startswith(f"{execution['open_loop_succeeded']}/2 worlds")
    assert text_of(page, "exec-replans") == f"median {execution['replans']['median']:g}, max {execution['replans']['max']}"
    worlds = page.find_elements(By.CSS_SELECTOR, "#exec-worlds li")
    assert [(li.get_attribute("data-succeeded"), li.get_attribute("data-open-loop")) for li in worlds] == [
        (str(r["succeeded"]).lower(), str(r["open_loop_succeeded"]).lower()) for r in execution["records"]]
    assert text_of(page, "plan-execution-progress").startswith("world 2 of 2 done")
    shot(page, "09-plan-executed")
