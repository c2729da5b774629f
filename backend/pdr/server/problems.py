"""User errors as HTTP answers: one error type for the routes and handlers for the library's.

Every error a client can cause ends as a 4xx JSON body ``{"detail": message, ...}`` with,
where known, ``field`` (a dotted settings or body path), ``range`` (the allowed bounds),
``line`` and ``column`` (in an uploaded file). Nothing a client sends should end in a 500;
the catch-all handler exists so that a bug still answers in the same shape.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field

from ..errors import FormatError, PdrError, PipelineError, SettingsError

log = logging.getLogger("pdr.server")


class FieldProblem(BaseModel):
    """One offending field: where, what is wrong, and what is allowed."""

    field: str
    message: str
    range: str | None = Field(default=None, description="Allowed bounds, e.g. '0.05 … 2.0'.")


class Problem(BaseModel):
    """The body of every 4xx answer."""

    detail: str
    field: str | None = None
    range: str | None = None
    line: int | None = None
    column: int | None = None
    errors: list[FieldProblem] | None = None


class ApiError(Exception):
    """An error to answer with ``status``; the routes raise it for every user error."""

    def __init__(self, status: int, detail: str, *, field: str | None = None,
                 range: str | None = None, line: int | None = None, column: int | None = None,
                 errors: list[FieldProblem] | None = None,
                 headers: dict[str, str] | None = None) -> None:
        super().__init__(detail)
        self.status = status
        self.problem = Problem(detail=detail, field=field, range=range, line=line,
                               column=column, errors=errors)
        self.headers = headers

    @classmethod
    def not_found(cls, what: str, ident: str) -> ApiError:
        return cls(404, f"no {what} with id {ident!r}")


#: The documented error answers, for ``responses=`` of routes.
def responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI entries for the given error codes, all with the :class:`Problem` body."""
    meaning = {400: "Bad request", 401: "Operator token missing or wrong", 404: "Not found",
               409: "Conflict", 413: "Too large", 415: "Unsupported media type",
               422: "Invalid input", 504: "The live worker did not answer; try again"}
    return {code: {"model": Problem, "description": meaning.get(code, "Error")}
            for code in codes}


def _answer(status: int, problem: Problem, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse(problem.model_dump(exclude_none=True), status_code=status,
                        headers=headers)


async def _api_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ApiError)
    return _answer(exc.status, exc.problem, exc.headers)


async def _format_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, FormatError)
    return _answer(422, Problem(detail=exc.reason, line=exc.line, column=exc.column))


async def _pdr_error(_: Request, exc: Exception) -> JSONResponse:
    status = 422 if isinstance(exc, SettingsError | PipelineError) else 400
    return _answer(status, Problem(detail=str(exc)))


async def _validation_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    problems = [FieldProblem(field=".".join(str(p) for p in item.get("loc", ())),
                             message=str(item.get("msg", "invalid")))
                for item in exc.errors()]
    first = problems[0] if problems else FieldProblem(field="", message="invalid request")
    return _answer(422, Problem(detail=f"{first.field}: {first.message}", field=first.field,
                                errors=problems))


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unexpected error answering %s %s", request.method, request.url.path,
                  exc_info=exc)
    return _answer(500, Problem(detail="internal error (a bug: see the server log)"))


def install(app: FastAPI) -> None:
    """Register the handlers on ``app``."""
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(FormatError, _format_error)
    app.add_exception_handler(PdrError, _pdr_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(Exception, _unexpected)
