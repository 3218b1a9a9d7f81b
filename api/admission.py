"""Admission of expensive requests: a few run at once, the others are told to come back (503).

The service answers on a fixed number of worker threads. Without a bound, eight clients sending
scenes of a thousand regions kept all of them busy and `/health` went unanswered for minutes.
So a request that is expensive (a body of more than LIGHT_BODY bytes, a scene to load into the
rule base, a Prolog query, an automaton over many letters) takes one of `HEAVY_REQUESTS` slots for its duration, and when none
is free it is refused at once with 503 and `Retry-After`, holding no worker while it waits.
Requests carrying the service's bearer token (its own planners and editors) are not counted:
only clients without it can be many and unknown. Small questions about loaded scenes, and
`/health`, never wait for a slot.
"""

from __future__ import annotations

import threading

from flask import current_app, g, request

from api.auth import has_token
from api.problems import Problem

#: Bodies up to this size are read without a slot (a planner's questions are a few KB).
LIGHT_BODY = 64 * 1024


class Admission:
    """The slots of one service."""

    def __init__(self, slots: int):
        self.slots = slots
        self._free = threading.BoundedSemaphore(slots)

    def take(self) -> None:
        """Take a slot for the current request (once; kept until it ends), or refuse it."""
        if g.get("heavy_slot") or has_token():
            return
        if not self._free.acquire(blocking=False):
            raise Problem(503, "busy", f"the service is answering {self.slots} expensive requests "
                          "already, the most it takes at once from clients without its token; "
                          "try again shortly", headers={"Retry-After": "1"})
        g.heavy_slot = True

    def release(self, exc=None) -> None:
        if g.pop("heavy_slot", False):
            self._free.release()


def heavy() -> None:
    """Count the current request as expensive (see the module's docstring)."""
    current_app.extensions["ontoplan.admission"].take()


def register(app, slots: int) -> None:
    """Install admission in `app`: large bodies take a slot before they are parsed."""
    admission = app.extensions["ontoplan.admission"] = Admission(slots)

    @app.before_request
    def admit_large_bodies():
        if (request.content_length or 0) > LIGHT_BODY:
            admission.take()

    app.teardown_request(admission.release)
