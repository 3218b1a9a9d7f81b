"""`RemoteKnowledgeBase`: the KnowledgeBase protocol (planner_backend/system.py) over the HTTP
service of `ontoplan serve`, answering exactly as `kb.local.LocalKnowledgeBase` does.

One kept-alive HTTP/1.1 connection (the planner asks thousands of times), a connect timeout and a
read timeout on every request: a service that is down, refuses connections or stops answering
raises `kb.errors.ServiceUnavailable` (CLI exit 4) with a message saying which, never a hang.
The standard library's http.client rather than requests or urllib3: a planner's question is a
small JSON body on one connection, which needs none of their pooling, retries or sessions, and
each cost the client several times the CPU of http.client per question (bench/README.md,
"Planning through the knowledge service"). The service's problems come back as the errors they were raised as
(`FormulaError` with its position, `SceneError`/`BadInput` with the field), so the CLI reports
them the same way.

    kb = RemoteKnowledgeBase("http://127.0.0.1:8000", timeout=10)
    sid = kb.load(scene)                 # stores the scene unless the service has it already
    kb.evaluate(sid)["simplified"]
    kb.normal_form("F (p1 & F p2)")      # ('eventually', ('and', ('prop', 'p1'), ...)): no Prolog here

It needs nothing of the knowledge stack (no pyswip, rdflib or SWI-Prolog): a planner with it
asks the service for every answer of the rule base, normal forms included.
"""

from __future__ import annotations

import http.client
import json
import math
import os
import socket
import threading
import time
from typing import Sequence
from urllib.parse import urlsplit

from kb.errors import BadInput, FormulaError, OntologyError, SceneError, ServiceUnavailable

TOKEN_ENV = "ONTOPLAN_API_TOKEN"
#: The environment variable that sets the default read timeout (seconds).
TIMEOUT_ENV = "ONTOPLAN_KB_TIMEOUT"
_ERRORS = {"bad-scene": SceneError, "bad-ontology": OntologyError}
#: Normal forms remembered per client (a formula's never changes): a planner asks for those of
#: φ and ψ again at every re-plan and certification.
NORMAL_FORMS_KEPT = 256


def _timeout_from_environment() -> float:
    """`$ONTOPLAN_KB_TIMEOUT` in seconds (30 when unset); BadInput naming it unless it is a
    positive finite number (http.client and the socket refuse the rest with a traceback)."""
    text = os.environ.get(TIMEOUT_ENV) or "30"
    try:
        timeout = float(text)
    except ValueError:
        timeout = math.nan
    if not (math.isfinite(timeout) and 0 < timeout <= 86400):
        raise BadInput(f"expected seconds in (0, 86400], got {text[:40]!r}", TIMEOUT_ENV)
    return timeout


def _ast(value) -> tuple:
    """A kb.ltl AST from its JSON (nested arrays): tuples all the way down."""
    return tuple(_ast(part) if isinstance(part, list) else part for part in value)


class RemoteKnowledgeBase:
    """The knowledge service at `url`. `timeout` bounds waiting for an answer (default
    `$ONTOPLAN_KB_TIMEOUT`, else 30 s), `connect_timeout` waiting for a connection; `token`
    (default `$ONTOPLAN_API_TOKEN`) is needed only to store a scene the service does not hold;
    with `store_scenes` false a scene the service holds otherwise is refused instead (a plan
    job's worker must not replace the scene it was given)."""

    def __init__(self, url: str, timeout: float | None = None, *, connect_timeout: float = 3.0,
                 token: str | None = None, store_scenes: bool = True):
        self.url = url.rstrip("/")
        try:  # urlsplit and its port refuse a bad IPv6 literal, a port not a number or past 65535
            parts = urlsplit(self.url)
            address = (parts.hostname, parts.port)
        except ValueError as exc:
            raise BadInput(f"expected an http:// or https:// URL, got {url!r} ({exc})", "url") from None
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise BadInput(f"expected an http:// or https:// URL, got {url!r}", "url")
        self._connection_type = http.client.HTTPSConnection if parts.scheme == "https" else http.client.HTTPConnection
        self._address = address
        self._prefix = parts.path
        if timeout is None:
            timeout = _timeout_from_environment()
        self.timeout, self.connect_timeout = timeout, connect_timeout
        self.token = token if token is not None else os.environ.get(TOKEN_ENV)
        self._connection: http.client.HTTPConnection | None = None
        self._lock = threading.Lock()  # one request at a time on the one connection
        self.store_scenes = store_scenes
        self._normal_forms: dict[tuple, tuple] = {}
        self._constants: dict | None = None
        self.query_count = 0

    # --- the KnowledgeBase protocol -----------------------------------------------------------

    def load(self, scene) -> str:
        """Make sure the service holds `scene` (stored under its name); returns its id."""
        found = self._request("GET", f"/v1/scenes/{scene.name}", missing_ok=True)
        if found is not None and found == scene.to_dict():
            return scene.name
        if not self.store_scenes:
            held = "no scene" if found is None else "another scene than the one to plan (replaced since?)"
            raise BadInput(f"the service at {self.url} holds {held} under {scene.name!r}", "scene_id")
        return self._request("PUT", f"/v1/scenes/{scene.name}", payload=scene.to_dict())["id"]

    def evaluate(self, scene_id: str, formula: str | None = None) -> dict:
        body = {"scene_id": scene_id}
        if formula is not None:
            body["formula"] = formula
        return self._request("POST", "/v1/evaluate", payload=body)

    def inference(self, scene_id: str, state: dict, previous: dict | None = None,
                  focus=None) -> dict:
        body = {"scene_id": scene_id, "state": state}
        if previous is not None:
            body["previous"] = previous
        if focus is not None:
            body["focus"] = list(focus)
        return self._request("POST", "/v1/inference", payload=body)

    def validity(self, scene_id: str, state: dict, contacts: Sequence[str]) -> dict:
        return self._request("POST", "/v1/validity",
                             payload={"scene_id": scene_id, "state": state, "contacts": list(contacts)})

    def validity_batch(self, scene_id: str, checks) -> list[dict]:
        body = {"scene_id": scene_id,
                "checks": [{"state": state, "contacts": list(contacts)} for state, contacts in checks]}
        return self._request("POST", "/v1/validity/batch", payload=body)["results"]

    def normal_form(self, formula: str, propositions: Sequence[str] | None = None) -> tuple:
        key = (formula, None if propositions is None else tuple(propositions))
        if key not in self._normal_forms:
            body = {"formula": formula}
            if propositions is not None:
                body["propositions"] = list(propositions)
            if len(self._normal_forms) >= NORMAL_FORMS_KEPT:
                self._normal_forms.pop(next(iter(self._normal_forms)))
            self._normal_forms[key] = _ast(self._request("POST", "/v1/normal-form", payload=body)["ast"])
        return self._normal_forms[key]

    def constants(self) -> dict:
        if self._constants is None:  # the service's rules do not change while it runs
            self._constants = self._request("GET", "/v1/constants")
        return dict(self._constants)

    # --- HTTP -----------------------------------------------------------------------------------

    def _request(self, method: str, path: str, *, payload: dict | None = None,
                 headers: dict | None = None, missing_ok: bool = False):
        """One question. With the token, it is sent with every request: the service answers its
        token holders without counting them among its expensive requests (api/admission.py);
        without it, a 503 `busy` is asked again after its Retry-After, within the timeout."""
        self.query_count += 1
        headers = dict(headers or {})
        if self.token:
            headers.setdefault("Authorization", f"Bearer {self.token}")
        body = None
        if payload is not None:
            body = json.dumps(payload).encode("utf-8")
            headers["Content-Type"] = "application/json"
        give_up = time.monotonic() + self.timeout
        while True:
            with self._lock:
                status, reason, data, retry_after = self._exchange(method, path, body, headers)
            if status != 503 or retry_after is None or time.monotonic() + retry_after > give_up \
                    or b"problem:busy" not in data:
                break
            time.sleep(retry_after)
        if status == 404 and missing_ok:
            return None
        if status >= 400:
            raise self._error(status, reason, data)
        try:
            return json.loads(data)
        except ValueError:
            raise ServiceUnavailable(f"the service at {self.url} answered {method} {path} with "
                                     "something that is not JSON (is it an ontoplan service?)") from None

    def _exchange(self, method: str, path: str, body: bytes | None,
                  headers: dict) -> tuple[int, str, bytes, float | None]:
        """One request and its answer on the kept-alive connection. A connection the service
        closed since the last answer is opened again once (every request here may be repeated:
        the reasoning ones change nothing, a PUT stores the same scene)."""
        while True:
            reused = self._connection is not None
            connection = self._connection or self._connect()
            try:
                connection.request(method, self._prefix + path, body=body, headers=headers)
                response = connection.getresponse()
                data = response.read()
            except (http.client.RemoteDisconnected, ConnectionResetError, BrokenPipeError) as exc:
                self._close()
                if reused:
                    continue
                raise self._unreachable(exc) from None
            except TimeoutError:
                self._close()
                raise ServiceUnavailable(f"the knowledge service at {self.url} did not answer "
                                         f"{method} {path} within {self.timeout} s") from None
            except (OSError, http.client.HTTPException) as exc:
                self._close()
                raise self._unreachable(exc) from None
            if response.will_close:
                self._close()
            try:
                retry_after = float(response.getheader("Retry-After") or "")
            except ValueError:
                retry_after = None
            return response.status, response.reason, data, retry_after

    def _connect(self) -> http.client.HTTPConnection:
        connection = self._connection_type(*self._address, timeout=self.connect_timeout)
        try:
            connection.connect()
        except TimeoutError:
            raise ServiceUnavailable(f"the knowledge service at {self.url} did not accept a "
                                     f"connection within {self.connect_timeout} s") from None
        except OSError as exc:
            raise self._unreachable(exc) from None
        connection.sock.settimeout(self.timeout)
        # http.client writes a request's head and body with two sends: with Nagle's algorithm the
        # body then waits for the ACK of the head, which the service delays (it has nothing to
        # answer before the body comes) whenever the planner pauses between questions
        # (bench/README.md). urllib3 sets the same option.
        connection.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._connection = connection
        return connection

    def _close(self) -> None:
        if self._connection is not None:
            self._connection.close()
            self._connection = None

    def _unreachable(self, exc: Exception) -> ServiceUnavailable:
        return ServiceUnavailable(f"the knowledge service at {self.url} cannot be reached "
                                  f"({type(exc).__name__}: {exc})")

    def _error(self, status: int, reason: str, data: bytes) -> Exception:
        """The exception a problem+json answer stands for."""
        try:
            problem = json.loads(data)
        except ValueError:
            problem = {}
        if not isinstance(problem, dict):
            problem = {}
        detail = problem.get("detail") or reason or f"HTTP {status}"
        kind = str(problem.get("type", "")).rpartition(":")[2]
        if status >= 500:
            return ServiceUnavailable(f"the knowledge service at {self.url} failed: {detail}")
        if kind == "bad-formula":
            return FormulaError(detail, problem.get("position"))
        where = problem.get("field")
        if status in (401, 403):
            return BadInput(f"{detail} (the service holds no scene of this name yet; set "
                            f"{TOKEN_ENV} to let the planner store it)", where)
        return _ERRORS.get(kind, BadInput)(detail, where)
