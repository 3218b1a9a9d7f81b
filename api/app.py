"""The knowledge service over HTTP/JSON: a Flask app built by `create_app` (flaskr style).

(`api` is a namespace package like `kb` and `planner_backend`, so the factory lives here.)

Why flask-smorest: it is maintained, and one set of marshmallow schemas (api/schemas.py) both
validates every request and generates the OpenAPI 3 document at `/openapi.json`, so the two cannot
drift apart. One blueprint per resource: health, scenes, reasoning, automaton, query, plans;
and the web page at `/` (api/page.py, a plain Flask blueprint: it is not part of the JSON API).
What the blueprints share with the app (its knowledge base and plan jobs) is api/extensions.py,
which both import, so that no blueprint imports the factory.

    app = create_app({"DATA_DIR": "/var/lib/ontoplan", "API_TOKEN": "s3cret"})
"""

from __future__ import annotations

from http import HTTPStatus

from flask import Flask, request
from flask_smorest import Api

from api import (admission, automaton, bodies, constants, extensions, health, normal_form, page, plans, query,
                 reasoning, scenes)
from api.auth import check_token
from api.problems import PROBLEM_MIME, Problem, register_error_handlers
from api.openapi_rules import SchemaRules, exclusive_bounds, nullable_nested, object_sizes, variants_property
from api.schemas import ProblemSchema
from api.store import default_data_dir
from kb.version import __version__

#: The largest request body accepted (a scene or an OWL file), in bytes.
MAX_BODY = 4 * 1024 * 1024
#: What a browser may do with an answer of the API (the page's files set their own policy): run
#: nothing, load nothing, be framed nowhere, as a sandboxed document of no origin. An uploaded
#: OWL served back as application/rdf+xml could otherwise run a script of its literals on the
#: service's origin, where the page keeps the token.
DEFENSIVE_HEADERS = {"X-Content-Type-Options": "nosniff",
                     "Content-Security-Policy": "default-src 'none'; frame-ancestors 'none'; sandbox"}


class ProblemApi(Api):
    """flask-smorest's Api with errors documented and sent as application/problem+json."""

    ERROR_SCHEMA = ProblemSchema

    def _register_error_handlers(self):
        register_error_handlers(self._app)

    def _register_responses(self):
        for status in HTTPStatus:
            if status >= 400:
                self.spec.components.response(status.name, {
                    "description": status.phrase,
                    "content": {PROBLEM_MIME: {"schema": self.ERROR_SCHEMA}}}, lazy=True)
        self.spec.components.response("DEFAULT_ERROR", {
            "description": "a problem (RFC 9457)",
            "content": {PROBLEM_MIME: {"schema": self.ERROR_SCHEMA}}}, lazy=True)


def create_app(config: dict | None = None) -> Flask:
    """The service. Config: `DATA_DIR` (scenes, plan outputs, plan jobs), `API_TOKEN` (None: writes
    are refused), `PLAN_WORKERS`, `PLAN_QUEUE` (jobs running at once, jobs waiting at most),
    `DASK_SCHEDULER` (an address: plan jobs run on that Dask cluster, whose workers ask for
    knowledge at `PUBLIC_URL`, which `ontoplan serve` sets once it listens),
    `REASONING_TIME_LIMIT` (seconds a request's reasoning may take), `HEAVY_REQUESTS` (expensive
    requests without the token answered at once, api/admission.py)."""
    app = Flask("ontoplan")
    app.config.update(
        DATA_DIR=str(default_data_dir()),
        API_TOKEN=None,
        PLAN_WORKERS=1,
        PLAN_QUEUE=4,
        DASK_SCHEDULER=None,
        PUBLIC_URL=None,
        REASONING_TIME_LIMIT=10.0,
        HEAVY_REQUESTS=2,
        MAX_CONTENT_LENGTH=MAX_BODY,
        API_TITLE="ontoplan knowledge service",
        API_VERSION=__version__,
        OPENAPI_VERSION="3.0.3",
        OPENAPI_URL_PREFIX="/",
        OPENAPI_JSON_PATH="openapi.json",
        API_SPEC_OPTIONS={
            "info": {"description": "Reasoning of the ontoplan rule base (docs/CONTRACT.md, section 4)."},
            "components": {"securitySchemes": {"bearerAuth": {"type": "http", "scheme": "bearer"}}},
        },
    )
    app.config.update(config or {})

    extensions.init_app(app)
    api = ProblemApi(app, spec_kwargs={"extra_plugins": [SchemaRules()]})
    bodies.register(app, api)
    admission.register(app, app.config["HEAVY_REQUESTS"])
    for attribute in (exclusive_bounds, object_sizes, variants_property, nullable_nested):
        api.ma_plugin.converter.add_attribute_function(attribute)
    app.json.sort_keys = False
    for module in (health, scenes, reasoning, automaton, normal_form, constants, query, plans):
        api.register_blueprint(module.blp)
    app.register_blueprint(page.blp)

    @app.after_request
    def defend(response):
        """Every answer says its type is what it says (nosniff) and carries a policy, the
        API's unless the page set its own."""
        for name, value in DEFENSIVE_HEADERS.items():
            response.headers.setdefault(name, value)
        return response

    @app.before_request
    def refuse_unknown_media_types():
        """Bodies must be of a type the endpoint reads (JSON unless the view says otherwise);
        a request that needs the token is told so first."""
        if request.method in ("POST", "PUT", "PATCH") and request.url_rule is not None:
            view = app.view_functions.get(request.endpoint)
            if getattr(view, "requires_token", False):
                check_token()
            accepted = getattr(view, "accepts", ("application/json",))
            if request.mimetype not in accepted and (request.content_length or request.mimetype):
                raise Problem(415, "unsupported-media-type",
                              f"send the body as {' or '.join(accepted)}, not "
                              f"{request.mimetype or 'without a Content-Type'}", field="Content-Type")

    return app

