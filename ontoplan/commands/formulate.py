"""`ontoplan formulate SCENE -o scene.owl`: OntologyFormulation (docs/CONTRACT.md, section 3).

Writes the scene as OWL (RDF/XML) individuals of the project's ontology, and beside it a copy of
`ontoplan.owl` and a `catalog-v001.xml` resolving the import, so Protégé opens it from that folder.
Each file is replaced atomically and never written through a symbolic link; an ontoplan.owl there
that is not the project's (an edited copy) is kept unless --force.
"""

from __future__ import annotations

from kb.scene_files import load_scene


def register(sub):
    cmd = sub.add_parser("formulate", help="write the scene as OWL individuals (RDF/XML) for Protégé",
                         description=__doc__)
    cmd.add_argument("scene", metavar="SCENE", help="scene file (YAML, JSON or OWL)")
    cmd.add_argument("-o", "--output", required=True, metavar="FILE.owl",
                     help="the OWL file to write (ontoplan.owl and catalog-v001.xml go beside it)")
    cmd.add_argument("--force", action="store_true",
                     help="replace an ontoplan.owl beside FILE.owl that is not the project's "
                          "ontology (an edited copy), which is otherwise refused")
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from kb.protege_files import write_owl

    scene = load_scene(args.scene)
    return write_owl(scene, args.output, force=args.force), 0


def render(result) -> str:
    lines = [f"wrote {result['owl']} ({result['individuals']} individuals)"]
    lines += [f"  imports {iri} -> {path}" for iri, path in result["imports"].items()]
    lines.append(f"  catalog {result['catalog']}")
    return "\n".join(lines)
