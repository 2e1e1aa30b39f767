"""What every route needs: the service's parts, who is calling, and the job a path names.

The routers (api_library.py, api_jobs.py, api_session.py, pages.py) reach the service through
`request.app.state.service`, set once by create_app, so that a router module holds no state of
its own and one process may build several apps (the tests do).
"""

from __future__ import annotations

from dataclasses import dataclass

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from slam_bench.service.auth import Credentials, LoginThrottle, new_csrf_token, same_token
from slam_bench.service.errors import ApiError
from slam_bench.service.jobs_db import Job, JobStore
from slam_bench.service.library import Catalog
from slam_bench.service.runner import Runner
from slam_bench.service.settings import ServiceSettings

__all__ = [
    "BEARER",
    "JOB_ID_MAX",
    "Caller",
    "Service",
    "caller_of",
    "check_csrf",
    "csrf",
    "job_or_404",
    "reader",
    "service",
    "writer",
]

JOB_ID_MAX = 2**63 - 1  # SQLite's INTEGER: a larger id names no job (and must not reach it)
# Declares the bearer token in the OpenAPI document (each change lists it); the header itself
# is read by caller_of, which also accepts a browser session.
BEARER = HTTPBearer(auto_error=False, description="an API token from `serve --add-token`")


@dataclass(frozen=True)
class Caller:
    user: str | None
    via: str | None  # "token" | "session" | None


@dataclass
class Service:
    settings: ServiceSettings
    store: JobStore
    catalog: Catalog
    credentials: Credentials
    runner: Runner
    throttle: LoginThrottle


def service(request: Request) -> Service:
    svc: Service = request.app.state.service
    return svc


def caller_of(request: Request) -> Caller:
    auth = request.headers.get("authorization")
    if auth:
        scheme, _, token = auth.partition(" ")
        user = (
            service(request).credentials.token_user(token.strip())
            if scheme.lower() == "bearer"
            else None
        )
        if user is None:
            raise ApiError(401, "invalid API token", {"WWW-Authenticate": "Bearer"})
        return Caller(user, "token")
    user = request.session.get("user")
    return Caller(user, "session") if isinstance(user, str) else Caller(None, None)


def reader(request: Request) -> Caller:
    caller = caller_of(request)
    if caller.user is None and service(request).settings.reads == "closed":
        raise ApiError(
            401,
            "this service's reads are closed: log in or send an API token",
            {"WWW-Authenticate": "Bearer"},
        )
    return caller


def writer(
    request: Request, _token: HTTPAuthorizationCredentials | None = Depends(BEARER)
) -> Caller:
    caller = caller_of(request)
    if caller.user is None:
        raise ApiError(
            401,
            "log in or send an API token (Authorization: Bearer TOKEN) to change anything",
            {"WWW-Authenticate": "Bearer"},
        )
    if caller.via == "session":
        check_csrf(request, request.headers.get("x-csrf-token"))
    return caller


def check_csrf(request: Request, sent: str | None) -> None:
    if not same_token(sent, request.session.get("csrf")):
        raise ApiError(403, "CSRF token missing or wrong: reload the page and try again")


def csrf(request: Request) -> str:
    """The session's CSRF token, made on first use."""
    token = request.session.get("csrf")
    if not isinstance(token, str):
        token = new_csrf_token()
        request.session["csrf"] = token
    return token


def job_or_404(svc: Service, job_id: int) -> Job:
    job = svc.store.get(job_id) if 1 <= job_id <= JOB_ID_MAX else None
    if job is None:
        raise ApiError(404, f"no job {job_id}")
    return job
