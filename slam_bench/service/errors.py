"""Every error a client sees is one line of JSON, `{"error": "..."}`, never a traceback.

Expected problems (bad input, refused paths, a config mistake) say what is wrong in the
message slam_bench's own checks wrote; anything unexpected is logged on the server with its
traceback and reaches the client as "internal error" only.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match, Mount

from slam_bench.errors import ConfigError, SlamBenchError
from slam_bench.service.paths import PathRefused
from slam_bench.service.uploads import BadForm, DiskFull, TooLarge

__all__ = ["ApiError", "ErrorBody", "errors", "install_error_handlers", "one_line"]

LOG = logging.getLogger("slam_bench.service")
HTTP_METHODS = ("DELETE", "GET", "HEAD", "OPTIONS", "PATCH", "POST", "PUT")  # as sorted


class ApiError(Exception):
    def __init__(self, status: int, message: str, headers: dict[str, str] | None = None) -> None:
        super().__init__(message)
        self.status, self.message, self.headers = status, message, headers


class ErrorBody(BaseModel):
    """Every 4xx/5xx body: one line saying what is wrong."""

    error: str


_MEANING = {
    400: "The body does not parse, or a path is refused",
    401: "No caller, or an unknown API token",
    403: "Not yours, or the session's CSRF token is missing",
    404: "No such job or file",
    409: "The job has already ended",
    411: "An upload needs a Content-Length",
    413: "Larger than the service allows",
    422: "Refused: the message says which key or field and why",
    507: "Not enough free disk",
}


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The OpenAPI `responses` of a route's errors (each {"error": "..."}), so that the
    document names every status the route answers with; 422 replaces FastAPI's own
    validation-error body, which this service never sends."""
    return {c: {"model": ErrorBody, "description": _MEANING[c]} for c in codes}


def one_line(text: object) -> str:
    return " ".join(str(text).split())[:2000]


def error_response(
    status: int, message: str, headers: dict[str, str] | None = None
) -> JSONResponse:
    return JSONResponse({"error": one_line(message)}, status_code=status, headers=headers)


def _status_of(exc: SlamBenchError) -> int:
    if isinstance(exc, TooLarge):
        return 413
    if isinstance(exc, DiskFull):
        return 507
    if isinstance(exc, (PathRefused, BadForm)):
        return 400
    if isinstance(exc, ConfigError):
        return 422
    return 422


def _allowed(request: Request) -> str:
    """Every method of the path: Starlette's 405 names only the first route of it that it
    found (GET and POST /api/jobs are two routes). Asked of the app's routes one method at a
    time, because an included router matches for its routes (the static files' mount has no
    methods of its own)."""
    routes = [r for r in request.app.router.routes if not isinstance(r, Mount)]
    return ", ".join(
        method
        for method in HTTP_METHODS
        if any(r.matches({**request.scope, "method": method})[0] is Match.FULL for r in routes)
    )


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def _api(request: Request, exc: ApiError) -> JSONResponse:
        return error_response(exc.status, exc.message, exc.headers)

    @app.exception_handler(SlamBenchError)
    async def _ours(request: Request, exc: SlamBenchError) -> JSONResponse:
        return error_response(
            _status_of(exc), str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        )

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail if isinstance(exc.detail, str) else "request refused"
        headers = dict(getattr(exc, "headers", None) or {})
        if exc.status_code == 405:
            headers["Allow"] = _allowed(request)
        return error_response(exc.status_code, detail, headers or None)

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        first = errors[0] if errors else {}
        where = ".".join(str(p) for p in first.get("loc", ()) if p != "body")
        return error_response(422, f"{where or 'request'}: {first.get('msg', 'invalid')}")

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        LOG.exception("unexpected error on %s %s", request.method, request.url.path)
        return error_response(500, "internal error (the server's log has the details)")
