"""A schemathesis check of our own (SCHEMATHESIS_HOOKS=schemathesis_hooks): a request that
/openapi.json calls valid is never refused by the service's schemas. The operations of
tests/schemathesis.toml may refuse it with 422 for a rule beyond the schema (a problem without
`errors`); a problem listing `errors` is the marshmallow schemas refusing it, so the document
and the schemas that check requests disagree."""

import schemathesis
from schemathesis import GenerationMode


@schemathesis.check
def schema_valid_passes_the_schemas(ctx, response, case):
    if case.meta is None or case.meta.generation.mode != GenerationMode.POSITIVE:
        return None
    if response.status_code != 422 or "problem+json" not in response.headers.get("content-type", [""])[0]:
        return None
    problem = response.json()
    if problem.get("errors"):
        raise AssertionError(f"a schema-valid request was refused by the service's schemas: "
                             f"{problem['errors']}")
    return None
