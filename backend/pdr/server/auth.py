"""The operator token: every route that changes something depends on :data:`Operator`.

Read-only routes need nothing. A changing route answers 401 (with ``WWW-Authenticate:
Bearer``) unless the request carries ``Authorization: Bearer <token>`` with the token of
:attr:`~.config.ServerConfig.operator_token`; the comparison takes constant time.
"""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from .problems import ApiError

_bearer = HTTPBearer(auto_error=False, description="The operator token (PDR_OPERATOR_TOKEN).")


def token_matches(expected: str, given: str | None) -> bool:
    """Whether ``given`` is the operator token (constant-time comparison)."""
    if not given or not expected:
        return False
    return secrets.compare_digest(given.encode("utf-8"), expected.encode("utf-8"))


def require_operator(request: Request, credentials: Annotated[
        HTTPAuthorizationCredentials | None, Depends(_bearer)]) -> None:
    """Refuse with 401 unless the request carries the operator's bearer token."""
    expected: str = request.app.state.operator_token
    given = credentials.credentials if credentials is not None else None
    if not token_matches(expected, given):
        reason = "missing" if given is None else "wrong"
        raise ApiError(401, f"this action needs the operator token ({reason}): send "
                       "'Authorization: Bearer <PDR_OPERATOR_TOKEN>'",
                       headers={"WWW-Authenticate": "Bearer"})


#: Add ``_: Operator`` to a route's parameters.
Operator = Annotated[None, Depends(require_operator)]
