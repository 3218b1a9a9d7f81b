"""Errors shared by every layer; each maps to one CLI exit code and one HTTP status."""


class OntoplanError(Exception):
    """Base class. `exit_code` is the CLI's, `status` the HTTP service's."""

    exit_code = 1
    status = 500
    kind = "error"

    def to_dict(self):
        return {"type": self.kind, "message": str(self)}


class BadInput(OntoplanError):
    """Input that breaks the contract: exit 3, HTTP 400/422. `where` names the field or position;
    `position` is a 0-based offset in a text (a formula, a document), when one is known."""

    exit_code = 3
    status = 422
    kind = "bad-input"

    def __init__(self, message, where=None, *, position=None):
        if where is None and position is not None:
            where = f"position {position}"
        said = position is not None and where in message  # the message names the position already
        super().__init__(f"{where}: {message}" if where and not said else message)
        self.where = where
        self.reason = message
        self.position = position

    def to_dict(self):
        d = super().to_dict()
        if self.where is not None:
            d["where"] = self.where
        if self.position is not None:
            d["position"] = self.position
        return d


class SceneError(BadInput):
    """A scene file that breaks the schema; `where` is the field path, e.g. `bodies[2].mass`."""

    kind = "bad-scene"


class FormulaError(BadInput):
    """An LTL formula that does not parse or is not supported; `position` is a 0-based offset."""

    kind = "bad-formula"

    def __init__(self, message, position=None, formula=None):
        super().__init__(message, position=position)
        self.formula = formula


class OntologyError(BadInput):
    """An OWL file that does not parse or does not describe a scene of the project's ontology."""

    kind = "bad-ontology"


class LimitExceeded(BadInput):
    """Input beyond one of the limits of kb.limits (docs/CONTRACT.md, "Limits"), refused before
    the work it would cost; `limit` is the bound it broke."""

    kind = "limit-exceeded"

    def __init__(self, message, where=None, *, limit=None, position=None):
        super().__init__(message, where, position=position)
        self.limit = limit

    def to_dict(self):
        d = super().to_dict()
        if self.limit is not None:
            d["limit"] = self.limit
        return d


class ReasoningTimeout(OntoplanError):
    """The reasoning of one request ran past its time limit and was stopped: HTTP 503 (try
    again later, or ask less), exit code 1 on the command line, where no limit is set."""

    exit_code = 1
    status = 503
    kind = "reasoning-time-limit"


class ServiceUnavailable(OntoplanError):
    """The HTTP knowledge service could not be reached or did not answer in time: exit 4."""

    exit_code = 4
    status = 503
    kind = "service-unavailable"
