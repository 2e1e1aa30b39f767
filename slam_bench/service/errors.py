"""Every error a client sees is one line of JSON, `{"error": "..."}`, never a traceback.

Expected problems (bad input, refused paths, a config mistake) say what is wrong in the
message slam_bench's own checks wrote; anything unexpected is logged on the server with its
traceback and reaches the client as "internal error" only.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from slam_bench.errors import ConfigError, SlamBenchError
from slam_bench.service.paths import PathRefused
from slam_bench.service.uploads import BadForm, DiskFull, TooLarge

__all__ = ["ApiError", "install_error_handlers", "one_line"]

LOG = logging.getLogger("slam_bench.service")


class ApiError(Exception):
    def __init__(self, status: int, message: str, headers: dict[str, str] | None = None) -> None:
        super().__init__(message)
        self.status, self.message, self.headers = status, message, headers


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
        return error_response(exc.status_code, detail, getattr(exc, "headers", None))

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
