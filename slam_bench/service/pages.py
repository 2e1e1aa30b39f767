"""The browser's pages (left out of the OpenAPI document): the job list, a job's live page, the
login form, and the files of a job's results folder (its report)."""

from __future__ import annotations

import mimetypes
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse
from jinja2 import Environment, FileSystemLoader, select_autoescape
from starlette.concurrency import run_in_threadpool
from starlette.responses import FileResponse, Response

from slam_bench import __version__
from slam_bench.results import layout
from slam_bench.service.auth import new_csrf_token
from slam_bench.service.context import caller_of, check_csrf, csrf, job_or_404, service
from slam_bench.service.errors import ApiError
from slam_bench.service.models import JobView
from slam_bench.service.paths import contained
from slam_bench.service.runner import JobFolder

__all__ = ["router"]

HERE = Path(__file__).resolve().parent
PAGE_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
    "style-src 'self' 'unsafe-inline'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "same-origin",
}
TEMPLATES = Environment(
    loader=FileSystemLoader(HERE / "templates"), autoescape=select_autoescape(["html"])
)

router = APIRouter(include_in_schema=False)


def _page(request: Request, name: str, status: int = 200, **context: Any) -> HTMLResponse:
    html = TEMPLATES.get_template(name).render(
        user=caller_of(request).user,
        csrf=csrf(request),
        reads=service(request).settings.reads,
        version=__version__,
        **context,
    )
    return HTMLResponse(html, status_code=status, headers=PAGE_HEADERS)


def _readable(request: Request) -> bool:
    return service(request).settings.reads == "open" or caller_of(request).user is not None


@router.get("/")
def index(request: Request) -> Response:
    if not _readable(request):
        return RedirectResponse("/login", status_code=303)
    return _page(request, "index.html")


@router.get("/jobs/{job_id}")
def job_page(job_id: int, request: Request) -> Response:
    if not _readable(request):
        return RedirectResponse("/login", status_code=303)
    job = job_or_404(service(request), job_id)
    return _page(request, "job.html", job=JobView.of(job).model_dump())


@router.get("/login")
def login_form(request: Request) -> HTMLResponse:
    return _page(request, "login.html")


@router.post("/login")
async def login(request: Request) -> Response:
    svc = service(request)
    form = await request.form(max_files=0, max_fields=4, max_part_size=4096)
    check_csrf(request, _text(form.get("csrf_token")))
    user, password = _text(form.get("user")), _text(form.get("password"))
    client = request.client.host if request.client else "?"
    if svc.throttle.blocked(client, user):
        return _page(
            request, "login.html", status=429, error="too many failed logins: wait a few minutes"
        )
    ok = await run_in_threadpool(svc.credentials.check_password, user, password)
    if not ok:
        svc.throttle.failed(client, user)
        return _page(request, "login.html", status=401, error="wrong user name or password")
    svc.throttle.succeeded(client, user)
    request.session.clear()
    request.session["user"] = user
    request.session["csrf"] = new_csrf_token()  # a new session gets a new token
    return RedirectResponse("/", status_code=303)


@router.post("/logout")
async def logout(request: Request) -> Response:
    form = await request.form(max_files=0, max_fields=2, max_part_size=4096)
    check_csrf(request, _text(form.get("csrf_token")))
    request.session.clear()
    return RedirectResponse("/login", status_code=303)


@router.get("/jobs/{job_id}/results/{path:path}")
def results_file(job_id: int, path: str, request: Request) -> Response:
    if not _readable(request):
        raise ApiError(401, "this service's reads are closed: log in first")
    job = job_or_404(service(request), job_id)
    root = JobFolder(service(request).settings.jobs_dir, job.id).results
    target = contained(root, path or f"{layout.REPORT_DIR}/index.html", "file")
    if target.is_dir():
        target = contained(root, f"{path.rstrip('/')}/index.html", "file")
    if not target.is_file():
        raise ApiError(404, f"no file {path!r} in job {job_id}'s results")
    media = mimetypes.guess_type(target.name)[0] or "application/octet-stream"
    return FileResponse(target, media_type=media, headers={"X-Content-Type-Options": "nosniff"})


@router.get("/healthz")
def healthz() -> JSONResponse:
    return JSONResponse({"ok": True})


def _text(value: Any) -> str:
    return value if isinstance(value, str) else ""
