"""The OpenAPI document, with the error answers as the server really gives them.

FastAPI documents a 422 as its own ``HTTPValidationError`` (a list under ``detail``); this
server answers every error with :class:`~.problems.Problem` (``detail`` a message). This
module rewrites the generated document once: every 422 refers to ``Problem``, and every
operation with a body also documents 400 (a body that cannot be parsed) and 413 (a body
over the size limit).
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from .problems import Problem

_REF = {"$ref": "#/components/schemas/Problem"}
_ERRORS = {"400": "The body cannot be parsed", "413": "The body is larger than the limit",
           "422": "Invalid input"}


def install(app: FastAPI) -> None:
    """Make ``app.openapi()`` return the corrected document (built once)."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = corrected(get_openapi(
                title=app.title, version=app.version, description=app.description,
                routes=app.routes))
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def corrected(document: dict[str, Any]) -> dict[str, Any]:
    """``document`` with the errors documented as :class:`Problem` answers."""
    schemas = document.setdefault("components", {}).setdefault("schemas", {})
    schemas["Problem"] = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    for defs_name, definition in schemas["Problem"].pop("$defs", {}).items():
        schemas.setdefault(defs_name, definition)
    for path in document.get("paths", {}).values():
        for operation in path.values():
            answers = operation.setdefault("responses", {})
            codes = ["422", "400", "413"] if "requestBody" in operation else ["422"]
            for code in codes:
                if code == "422" and code not in answers and not operation.get("parameters") \
                        and "requestBody" not in operation:
                    continue
                answers[code] = {"description": answers.get(code, {}).get(
                    "description", _ERRORS[code]),
                    "content": {"application/json": {"schema": _REF}}}
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)
    return document
