"""Scenes: stored on disk, read, listed, replaced, deleted; their OWL for Protégé.

A scene is sent as a contract document (JSON, or YAML as `application/yaml` or one of its older
names, read as the command line reads a scene file) or as the RDF/XML of `ontoplan formulate` (`Content-Type:
application/rdf+xml`). Before anything is stored it is parsed (the OWL into a
scratch rdflib graph), validated and loaded into the rule base; if any step fails the request gets
a 4xx naming what is wrong and the stored knowledge stays as it was.
"""

from __future__ import annotations

import marshmallow as ma
from flask import Response, jsonify, request, url_for
from api.bodies import Blueprint

from api.extensions import get_knowledge
from api.auth import requires_token
from api.problems import Problem, flatten_messages, problem_response
from api.schemas import SCENE_RULES, SceneCreated, SceneList, SceneSchema
from api.store import Unwritable
from kb import ltl
from kb.errors import BadInput
from kb.scene import Scene, scene_from_dict

blp = Blueprint("scenes", __name__, url_prefix="/v1/scenes", description="stored scenes")

OWL_MIME = "application/rdf+xml"
#: YAML's media type (RFC 9512) and the names it went by before, which clients still send.
YAML_MIMES = ("application/yaml", "application/x-yaml", "text/yaml", "text/x-yaml")
SCENE_BODY = {"required": True, "content": {
    "application/json": {"schema": SceneSchema},
    **{yaml_mime: {"schema": {"type": "string",
                              "description": "the scene document as YAML (docs/CONTRACT.md, section 1)"}}
       for yaml_mime in YAML_MIMES},
    OWL_MIME: {"schema": {"type": "string", "description": "RDF/XML written by `ontoplan formulate`"}}}}
#: What the service refuses of a scene it is to store, beyond SCENE_RULES.
STORED_SCENE_RULES = (f"{SCENE_RULES} A scene to store is also refused (422 on `formula`, with the "
                      "position) when its own task is not a formula of its regions that the service "
                      "can evaluate (docs/CONTRACT.md, section 2).")
OWL_BODY = {"required": True, "content": {OWL_MIME: {"schema": {"type": "string"}}}}
OWL_ANSWER = {"200": {"description": "the scene's OWL (RDF/XML)",
                      "content": {OWL_MIME: {"schema": {"type": "string"}}}}}


def accepts(*mimetypes):
    """Mark a view as reading bodies of these media types (checked before the view runs)."""

    def mark(view):
        view.accepts = mimetypes
        return view

    return mark


def scene_from_request(expected_id: str | None = None) -> tuple[Scene, str | None]:
    """The scene in the request body and the OWL text it came as (None for JSON)."""
    if request.mimetype == OWL_MIME:
        from kb.owl_reader import scene_from_owl

        owl = request.get_data(as_text=True)
        scene = scene_from_owl(owl, "body")
    elif request.mimetype in YAML_MIMES:
        from kb.scene_files import parse_scene_text

        scene, owl = parse_scene_text(request.get_data(as_text=True), "body"), None
    else:
        doc = request.get_json()
        try:
            SceneSchema().load(doc)
        except ma.ValidationError as exc:
            errors = flatten_messages(exc.messages)
            raise Problem(422, "bad-scene", f"{errors[0]['field']}: {errors[0]['message']}",
                          field=errors[0]["field"], errors=errors) from None
        scene, owl = scene_from_dict(doc, "body"), None
    if expected_id is not None and scene.name != expected_id:
        raise Problem(422, "bad-scene", f"the scene is named {scene.name!r} but the URL names "
                      f"{expected_id!r}; a scene's id is its name", field="name")
    check_task(scene)
    get_knowledge().load(scene)  # the rule base refuses what it cannot reason about
    return scene, owl


def check_task(scene: Scene) -> None:
    """Refuse a scene whose own task (`formula`) cannot be evaluated in it: it would be stored,
    and neither evaluated nor planned without a formula given along (422 on `formula`, with the
    position in it)."""
    if scene.formula is None:
        return
    try:
        ltl.normalize(scene.formula, scene.proposition_names)
    except BadInput as exc:
        raise Problem(422, exc.kind, f"formula: {exc.reason}", field="formula", position=exc.position,
                      limit=getattr(exc, "limit", None)) from None


def created(record, changed: bool, status_if_new: int):
    body = {"id": record.id, "revision": record.revision}
    status = status_if_new if changed and record.revision == 1 else 200
    return body, status, {"Location": url_for("scenes.scene", scene_id=record.id)}


def stored(scene_id: str):
    record = get_knowledge().store.get(scene_id)
    if record is None:
        raise Problem(404, "unknown-scene", f"no scene with id {scene_id!r} is stored", field="scene_id")
    return record


@blp.errorhandler(Unwritable)
def unwritable(exc):
    """Something that is not a record stands in the data directory under the id: the stored
    state conflicts with the request (409), which an operator clears, not the client."""
    return problem_response(Problem(409, "scene-unwritable", f"the stored scene cannot be changed: "
                                    f"{exc.strerror} (in the service's data directory)", field="scene_id"))


@blp.route("", methods=["GET"])
@blp.response(200, SceneList)
def scene_list():
    """The stored scenes."""
    return {"scenes": [r.summary() for r in get_knowledge().store.list()]}


@blp.route("", methods=["POST"])
@requires_token
@blp.doc(requestBody=SCENE_BODY, description=STORED_SCENE_RULES)
@blp.response(201, SceneCreated)
@blp.alt_response(200, schema=SceneCreated, description="this very scene was stored already", success=True)
@blp.alt_response(409, "CONFLICT")
@accepts("application/json", *YAML_MIMES, OWL_MIME)
def scene_create():
    """Store a new scene (its id is its name). The same scene again is a no-op (200); another
    scene of that name is a conflict (409: PUT /v1/scenes/{id} replaces it)."""
    scene, owl = scene_from_request()
    try:
        record, changed = get_knowledge().store.put(scene, owl=owl, create_only=True)
    except FileExistsError:
        raise Problem(409, "scene-exists", f"another scene named {scene.name!r} is stored; "
                      f"PUT /v1/scenes/{scene.name} replaces it", field="name") from None
    return created(record, changed, 201)


@blp.route("/<scene_id:scene_id>", methods=["GET"], endpoint="scene")
@blp.response(200, SceneSchema)
def scene_get(scene_id):
    """The scene as a contract document."""
    return jsonify(stored(scene_id).scene.to_dict())


@blp.route("/<scene_id:scene_id>", methods=["PUT"])
@requires_token
@blp.doc(requestBody=SCENE_BODY, description=STORED_SCENE_RULES)
@blp.response(200, SceneCreated)
@blp.alt_response(201, schema=SceneCreated, description="stored as a new scene", success=True)
@accepts("application/json", *YAML_MIMES, OWL_MIME)
def scene_put(scene_id):
    """Store the scene under its id, replacing what was there."""
    scene, owl = scene_from_request(scene_id)
    record, changed = get_knowledge().store.put(scene, owl=owl)
    return created(record, changed, 201)


@blp.route("/<scene_id:scene_id>", methods=["DELETE"])
@requires_token
@blp.response(204)
def scene_delete(scene_id):
    """Forget the scene."""
    if not get_knowledge().store.delete(scene_id):
        raise Problem(404, "unknown-scene", f"no scene with id {scene_id!r} is stored", field="scene_id")
    return ""


@blp.route("/<scene_id:scene_id>/ontology", methods=["GET"])
@blp.doc(responses=OWL_ANSWER)
def ontology_get(scene_id):
    """The scene's OWL (RDF/XML) for Protégé: the uploaded file when it came as OWL, else the
    OntologyFormulation of the scene."""
    record = stored(scene_id)
    if record.owl is not None:
        text = record.owl
    else:
        from kb.rdfxml_writer import scene_to_owl

        text = scene_to_owl(record.scene)
    return Response(text, mimetype=OWL_MIME,  # a file to save, never a document to render
                    headers={"Content-Disposition": f'attachment; filename="{scene_id}.owl"'})


@blp.route("/<scene_id:scene_id>/ontology", methods=["PUT"])
@requires_token
@blp.doc(requestBody=OWL_BODY, description=f"The file must be a scene formulated as OWL (RDF/XML). {STORED_SCENE_RULES}")
@blp.response(200, SceneCreated)
@accepts(OWL_MIME)
def ontology_put(scene_id):
    """Replace the scene with an edited OWL file: parsed, validated and loaded into the rule
    base first; on any error the stored scene stays unchanged (4xx naming the error)."""
    stored(scene_id)
    scene, owl = scene_from_request(scene_id)
    record, _ = get_knowledge().store.put(scene, owl=owl)
    return {"id": record.id, "revision": record.revision}
