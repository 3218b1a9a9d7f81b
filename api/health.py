"""GET /health: liveness and the versions of SWI-Prolog and of the project ontology."""

from flask import current_app
from api.bodies import Blueprint

from api.extensions import get_knowledge
from api.schemas import HealthSchema
from kb.engine import Var, get_engine
from kb.version import __version__

blp = Blueprint("health", __name__, description="liveness")


def prolog_version() -> str:
    (number,) = get_engine().once("system", "current_prolog_flag", "version", Var())
    return f"{number // 10000}.{number // 100 % 100}.{number % 100}"


@blp.route("/health")
@blp.response(200, HealthSchema)
def health():
    """Liveness, SWI-Prolog's version and the ontology's (`owl:versionInfo`)."""
    from kb.formulation import ontology_version

    get_knowledge().kb  # the rule base is loaded: the service can answer
    return {"status": "ok", "ontoplan": __version__, "swi_prolog": prolog_version(),
            "ontology": ontology_version(), "writes_enabled": bool(current_app.config.get("API_TOKEN"))}
