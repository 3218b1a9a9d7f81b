"""`RemoteKnowledgeBase`: the KnowledgeBase protocol (planner_backend/system.py) over the HTTP
service of `ontoplan serve`, answering exactly as `kb.local.LocalKnowledgeBase` does.

One urllib3 connection pool (kept-alive connections: the planner asks thousands of times), a
connect timeout and a read timeout on every request: a service that is down, refuses connections
or stops answering raises `kb.errors.ServiceUnavailable` (CLI exit 4) with a message saying which,
never a hang. urllib3 rather than requests, on which it stands: a planner's question is a small
JSON body on a kept-alive connection, and requests' session machinery (hooks, cookies, request
preparation) cost about 1.5 ms of the 3 ms a round trip took on loopback, urllib3 0.3 ms. The service's problems come back as the errors they were raised as (`FormulaError` with its
position, `SceneError`/`BadInput` with the field), so the CLI reports them the same way.

    kb = RemoteKnowledgeBase("http://127.0.0.1:8000", timeout=10)
    sid = kb.load(scene)                 # stores the scene unless the service has it already
    kb.evaluate(sid)["simplified"]
"""

from __future__ import annotations

import json as _json
import os
from typing import Sequence

import urllib3
from urllib3.exceptions import ConnectTimeoutError, HTTPError, NewConnectionError, ReadTimeoutError

from kb.errors import BadInput, FormulaError, OntologyError, SceneError, ServiceUnavailable

TOKEN_ENV = "ONTOPLAN_API_TOKEN"
#: The environment variable that sets the default read timeout (seconds).
TIMEOUT_ENV = "ONTOPLAN_KB_TIMEOUT"
_ERRORS = {"bad-scene": SceneError, "bad-ontology": OntologyError}


class RemoteKnowledgeBase:
    """The knowledge service at `url`. `timeout` bounds waiting for an answer (default
    `$ONTOPLAN_KB_TIMEOUT`, else 30 s), `connect_timeout` waiting for a connection; `token`
    (default `$ONTOPLAN_API_TOKEN`) is needed only to store a scene the service does not hold."""

    def __init__(self, url: str, timeout: float | None = None, *, connect_timeout: float = 3.0,
                 token: str | None = None):
        self.url = url.rstrip("/")
        if timeout is None:
            timeout = float(os.environ.get(TIMEOUT_ENV) or 30.0)
        self.timeout = urllib3.Timeout(connect=connect_timeout, read=timeout)
        self.token = token if token is not None else os.environ.get(TOKEN_ENV)
        # no retries: a service that does not answer is reported at once (urllib3 drops a
        # kept-alive connection the service closed before reusing it)
        self._pool = urllib3.PoolManager(maxsize=4, timeout=self.timeout, retries=False)
        self.query_count = 0

    # --- the KnowledgeBase protocol -----------------------------------------------------------

    def load(self, scene) -> str:
        """Make sure the service holds `scene` (stored under its name); returns its id."""
        found = self._request("GET", f"/v1/scenes/{scene.name}", missing_ok=True)
        if found is not None and found == scene.to_dict():
            return scene.name
        headers = {"Authorization": f"Bearer {self.token}"} if self.token else {}
        return self._request("PUT", f"/v1/scenes/{scene.name}", json=scene.to_dict(), headers=headers)["id"]

    def evaluate(self, scene_id: str, formula: str | None = None) -> dict:
        body = {"scene_id": scene_id}
        if formula is not None:
            body["formula"] = formula
        return self._request("POST", "/v1/evaluate", json=body)

    def inference(self, scene_id: str, state: dict, previous: dict | None = None) -> dict:
        body = {"scene_id": scene_id, "state": state}
        if previous is not None:
            body["previous"] = previous
        return self._request("POST", "/v1/inference", json=body)

    def validity(self, scene_id: str, state: dict, contacts: Sequence[str]) -> dict:
        return self._request("POST", "/v1/validity",
                             json={"scene_id": scene_id, "state": state, "contacts": list(contacts)})

    def validity_batch(self, scene_id: str, checks) -> list[dict]:
        body = {"scene_id": scene_id,
                "checks": [{"state": state, "contacts": list(contacts)} for state, contacts in checks]}
        return self._request("POST", "/v1/validity/batch", json=body)["results"]

    # --- HTTP -----------------------------------------------------------------------------------

    def _request(self, method: str, path: str, *, json: dict | None = None, headers: dict | None = None,
                 missing_ok: bool = False):
        self.query_count += 1
        headers = dict(headers or {})
        body = None
        if json is not None:
            body = _json.dumps(json).encode("utf-8")
            headers["Content-Type"] = "application/json"
        try:
            response = self._pool.request(method, self.url + path, body=body, headers=headers)
        except HTTPError as exc:
            raise self._unavailable(method, path, exc) from None
        if response.status == 404 and missing_ok:
            return None
        if response.status >= 400:
            raise self._error(response)
        try:
            return _json.loads(response.data)
        except ValueError:
            raise ServiceUnavailable(f"the service at {self.url} answered {method} {path} with "
                                     "something that is not JSON (is it an ontoplan service?)") from None

    def _unavailable(self, method: str, path: str, reason) -> ServiceUnavailable:
        """The ServiceUnavailable for a request that got no answer, saying why."""
        if isinstance(reason, NewConnectionError):  # a subclass of ConnectTimeoutError
            return ServiceUnavailable(f"the knowledge service at {self.url} cannot be reached "
                                      f"({reason})")
        if isinstance(reason, ConnectTimeoutError):
            return ServiceUnavailable(f"the knowledge service at {self.url} did not accept a "
                                      f"connection within {self.timeout.connect_timeout} s")
        if isinstance(reason, ReadTimeoutError):
            return ServiceUnavailable(f"the knowledge service at {self.url} did not answer "
                                      f"{method} {path} within {self.timeout.read_timeout} s")
        return ServiceUnavailable(f"the knowledge service at {self.url} cannot be reached "
                                  f"({type(reason).__name__}: {reason})")

    def _error(self, response) -> Exception:
        """The exception a problem+json answer stands for."""
        try:
            problem = _json.loads(response.data)
        except ValueError:
            problem = {}
        if not isinstance(problem, dict):
            problem = {}
        detail = problem.get("detail") or response.reason or f"HTTP {response.status}"
        kind = str(problem.get("type", "")).rpartition(":")[2]
        if response.status >= 500:
            return ServiceUnavailable(f"the knowledge service at {self.url} failed: {detail}")
        if kind == "bad-formula":
            return FormulaError(detail, problem.get("position"))
        where = problem.get("field")
        if response.status in (401, 403):
            return BadInput(f"{detail} (the service holds no scene of this name yet; set "
                            f"{TOKEN_ENV} to let the planner store it)", where)
        return _ERRORS.get(kind, BadInput)(detail, where)
