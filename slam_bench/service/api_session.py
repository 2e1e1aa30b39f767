"""The JSON API's session: who is calling, and the token a browser session's changes send."""

from __future__ import annotations

from fastapi import APIRouter, Request

from slam_bench.service.context import caller_of, csrf, service
from slam_bench.service.errors import errors
from slam_bench.service.models import Me

__all__ = ["router"]

router = APIRouter(prefix="/api", tags=["session"])


@router.get(
    "/me",
    summary="Who you are, and the CSRF token of the browser session",
    responses=errors(401),
)
def me(request: Request) -> Me:
    caller = caller_of(request)
    return Me(
        user=caller.user,
        via=caller.via,
        csrf_token=csrf(request) if caller.via != "token" else None,
        reads=service(request).settings.reads,
    )
