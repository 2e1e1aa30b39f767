"""The ASGI application: the JSON API (OpenAPI at /openapi.json, pages at /docs) and the pages.

Every change (upload, submit, cancel) needs a caller: an API token (`Authorization: Bearer`)
or a logged-in browser session, whose requests must also carry the session's CSRF token (the
`X-CSRF-Token` header the pages' scripts send, or the `csrf_token` field of the login and
logout forms). Reads are open or need a caller, as `reads:` in DIR/service.yaml says.
"""

from __future__ import annotations

import asyncio
import json
import mimetypes
import re
import shutil
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fastapi import Depends, FastAPI, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, StreamingResponse
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from fastapi.staticfiles import StaticFiles
from jinja2 import Environment, FileSystemLoader, select_autoescape
from starlette.concurrency import run_in_threadpool
from starlette.middleware.sessions import SessionMiddleware
from starlette.responses import FileResponse, Response

from slam_bench import __version__
from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration.builtins import BUILTINS
from slam_bench.results import layout
from slam_bench.service import submit
from slam_bench.service.archive import stream_tar_gz
from slam_bench.service.auth import (
    Credentials,
    LoginThrottle,
    new_csrf_token,
    same_token,
    session_key,
)
from slam_bench.service.errors import ApiError, errors, install_error_handlers
from slam_bench.service.jobs_db import FINAL, Job, JobStore
from slam_bench.service.library import Catalog
from slam_bench.service.live import snapshot
from slam_bench.service.paths import contained
from slam_bench.service.runner import JobFolder, Runner
from slam_bench.service.settings import ServiceSettings
from slam_bench.service.uploads import (
    StreamingForm,
    accept_upload,
    check_free_space,
    clear_staging,
    new_staging,
)

__all__ = ["create_app"]

HERE = Path(__file__).resolve().parent
SESSION_COOKIE = "slam_bench_session"
SESSION_AGE_S = 12 * 3600
MAX_JOB_BODY = 1 << 20  # a job is a config mapping: 1 MiB is plenty
FORM_SLACK = 1 << 16  # multipart boundaries and the small text fields beside the files
JOB_ID_MAX = 2**63 - 1  # SQLite's INTEGER: a larger id names no job (and must not reach it)
DIGITS = re.compile(r"[0-9]+")  # str.isdigit also takes digits such as '²'
SSE_POLL_S = 0.5
SSE_KEEPALIVE_S = 15.0
PAGE_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
    "style-src 'self' 'unsafe-inline'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "same-origin",
}


# Declares the bearer token in the OpenAPI document (each change lists it); the header itself
# is read by _caller, which also accepts a browser session.
BEARER = HTTPBearer(auto_error=False, description="an API token from `serve --add-token`")
SSE_EVENT = {  # one event of the stream (its `retry:` line sets no event)
    "type": "object",
    "required": ["event", "data"],
    "properties": {
        "event": {"type": "string", "enum": ["snapshot", "end"]},
        "data": {"type": "string", "description": "JSON: a snapshot as GET /api/jobs/{id}, or {}"},
    },
}
UPLOAD_BODY = {
    "required": True,
    "content": {
        "multipart/form-data": {
            "schema": {
                "type": "object",
                "required": ["name", "log"],
                "properties": {
                    "name": {"type": "string", "description": "the sequence's name"},
                    "log": {"type": "string", "format": "binary"},
                    "reference": {"type": "string", "format": "binary"},
                    "relations": {"type": "string", "format": "binary"},
                },
            }
        }
    },
}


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


def create_app(
    settings: ServiceSettings, *, run_jobs: bool = True, live_metrics: bool = True
) -> FastAPI:
    """`run_jobs=False` builds the app without its queue thread (unit tests of the API)."""
    for d in (settings.data, settings.library_dir, settings.uploads_dir, settings.jobs_dir):
        d.mkdir(parents=True, exist_ok=True)
    store = JobStore(settings.data / "jobs.sqlite")
    svc = Service(
        settings,
        store,
        Catalog(settings.library_dir, settings.uploads_dir),
        Credentials(settings.data),
        Runner(store, settings.jobs_dir, settings.max_jobs, live_metrics),
    )

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        clear_staging(settings.uploads_dir)  # left by uploads a killed server never finished
        svc.catalog.entries(None)  # start describing the library in the background
        if run_jobs:
            svc.runner.start()
        try:
            yield
        finally:
            if run_jobs:
                await run_in_threadpool(svc.runner.stop)
            svc.catalog.close()
            store.close()

    app = FastAPI(
        title="slam_bench testing service",
        version=__version__,
        lifespan=lifespan,
        description="Submit 2D laser SLAM benchmarks, watch them live, read their"
        " reports. Changes need `Authorization: Bearer TOKEN` (or a logged-in"
        ' browser session with its CSRF token); errors are `{"error": "..."}`.',
    )
    app.state.service = svc
    app.add_middleware(
        SessionMiddleware,
        secret_key=session_key(settings.data),
        session_cookie=SESSION_COOKIE,
        max_age=SESSION_AGE_S,
        same_site="strict",
        https_only=settings.secure_cookies,
    )
    install_error_handlers(app)
    app.mount("/static", StaticFiles(directory=HERE / "static"), name="static")
    templates = Environment(
        loader=FileSystemLoader(HERE / "templates"), autoescape=select_autoescape(["html"])
    )
    _api_routes(app, svc)
    _page_routes(app, svc, templates)
    return app


# ---------------------------------------------------------------------------------------------
# Who is calling


def _caller(request: Request) -> Caller:
    svc: Service = request.app.state.service
    auth = request.headers.get("authorization")
    if auth:
        scheme, _, token = auth.partition(" ")
        user = svc.credentials.token_user(token.strip()) if scheme.lower() == "bearer" else None
        if user is None:
            raise ApiError(401, "invalid API token", {"WWW-Authenticate": "Bearer"})
        return Caller(user, "token")
    user = request.session.get("user")
    return Caller(user, "session") if isinstance(user, str) else Caller(None, None)


def reader(request: Request) -> Caller:
    caller = _caller(request)
    if caller.user is None and request.app.state.service.settings.reads == "closed":
        raise ApiError(
            401,
            "this service's reads are closed: log in or send an API token",
            {"WWW-Authenticate": "Bearer"},
        )
    return caller


def writer(
    request: Request, _token: HTTPAuthorizationCredentials | None = Depends(BEARER)
) -> Caller:
    caller = _caller(request)
    if caller.user is None:
        raise ApiError(
            401,
            "log in or send an API token (Authorization: Bearer TOKEN) to change anything",
            {"WWW-Authenticate": "Bearer"},
        )
    if caller.via == "session":
        _check_csrf(request, request.headers.get("x-csrf-token"))
    return caller


def _check_csrf(request: Request, sent: str | None) -> None:
    if not same_token(sent, request.session.get("csrf")):
        raise ApiError(403, "CSRF token missing or wrong: reload the page and try again")


def _csrf(request: Request) -> str:
    token = request.session.get("csrf")
    if not isinstance(token, str):
        token = new_csrf_token()
        request.session["csrf"] = token
    return token


def _job_or_404(svc: Service, job_id: int) -> Job:
    job = svc.store.get(job_id) if 1 <= job_id <= JOB_ID_MAX else None
    if job is None:
        raise ApiError(404, f"no job {job_id}")
    return job


def _job_snapshot(svc: Service, job: Job) -> dict[str, Any]:
    folder = JobFolder(svc.settings.jobs_dir, job.id)
    info = job.public()
    info["report"] = (
        f"/jobs/{job.id}/results/{layout.REPORT_DIR}/index.html"
        if (folder.results / layout.REPORT_DIR / "index.html").is_file()
        else None
    )
    info["download"] = f"/api/jobs/{job.id}/results.tar.gz"
    return snapshot(
        info,
        job.runs,
        folder.results,
        folder.tmp,
        svc.runner.monitor_log(job.id),
        running=job.state not in FINAL,
        scans=folder.scan_totals(),
    )


# ---------------------------------------------------------------------------------------------
# The JSON API


def _api_routes(app: FastAPI, svc: Service) -> None:
    settings = svc.settings

    @app.get(
        "/api/sequences",
        tags=["library"],
        summary="The sequence library and your own uploads",
        responses=errors(401),
    )
    def sequences(caller: Caller = Depends(reader)) -> dict[str, Any]:
        return {"sequences": [e.to_dict() for e in svc.catalog.entries(caller.user)]}

    @app.get(
        "/api/algorithms",
        tags=["library"],
        summary="The built-in SLAMs and the configured commands",
        responses=errors(401),
    )
    def algorithms(caller: Caller = Depends(reader)) -> dict[str, Any]:
        out = [{"name": n, "kind": "builtin"} for n in BUILTINS]
        out += [{"name": a["name"], "kind": "command"} for a in settings.algorithms]
        return {"algorithms": out}

    @app.post(
        "/api/uploads",
        tags=["library"],
        status_code=201,
        summary="Upload a sequence (multipart: name, log, optional reference, relations)",
        description="`log` is a ROS 1 bag, a ROS 2 bag file (sqlite3 or MCAP), a CARMEN"
        " log (gzip too) or a tar/tar.gz/zip of a ROS 2 bag folder, recognised by content."
        " It is streamed to disk and read through by slam_bench's readers before it is"
        " accepted.",
        responses=errors(400, 401, 403, 411, 413, 422, 507),
        openapi_extra={"requestBody": UPLOAD_BODY},
    )
    async def upload(request: Request, caller: Caller = Depends(writer)) -> dict[str, Any]:
        assert caller.user is not None
        length = request.headers.get("content-length")
        if length is None or not DIGITS.fullmatch(length):
            raise ApiError(411, "an upload needs a Content-Length")
        limit = settings.upload_limit_bytes
        if int(length) > limit + FORM_SLACK:
            raise ApiError(
                413,
                f"upload of {int(length) / 2**20:.0f} MiB is larger than the"
                f" limit of {limit / 2**20:.0f} MiB",
            )
        check_free_space(settings.uploads_dir, int(length), settings.min_free_bytes)
        staging = new_staging(settings.uploads_dir)
        form = None
        try:  # the staging folder goes whatever happens, a refused content type included
            form = StreamingForm(
                request.headers.get("content-type", ""), staging, limit + FORM_SLACK
            )
            async for chunk in request.stream():
                form.feed(chunk)
            staged = form.finish()
            info = await run_in_threadpool(accept_upload, staged, caller.user, svc.catalog, limit)
        finally:
            if form is not None:
                form.close()
            await run_in_threadpool(_remove_tree, staging)
        return info.to_dict()

    @app.post(
        "/api/jobs",
        tags=["jobs"],
        status_code=201,
        summary="Submit a job: a benchmark config (JSON, or YAML as application/yaml)",
        description="The keys of a config file (sequences, algorithms, iterations, jobs,"
        " rate, limits, metrics), checked by the config file's own loader. Paths name"
        " `library/NAME` or `uploads/NAME`; algorithms are built-ins or configured"
        " commands by name.",
        openapi_extra={
            "requestBody": {
                "content": {
                    "application/json": {"schema": {"type": "object"}},
                    "application/yaml": {"schema": {"type": "string"}},
                },
                "required": True,
            }
        },
        responses=errors(400, 401, 403, 413, 422),
    )
    async def submit_job(request: Request, caller: Caller = Depends(writer)) -> dict[str, Any]:
        assert caller.user is not None
        body = await _small_body(request)
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if ctype in ("application/yaml", "application/x-yaml", "text/yaml"):
            mapping = load_yaml(body.decode("utf-8", "replace"), submit.LABEL, ConfigError)
        else:
            try:
                mapping = json.loads(body)
            except ValueError as exc:
                raise ApiError(400, f"body is not JSON ({exc})") from None
            except RecursionError:
                raise ApiError(400, "body is nested too deeply to be a config") from None
        data, config = await run_in_threadpool(
            submit.check_job, mapping, caller.user, settings, svc.catalog
        )
        job = svc.store.add(caller.user, data, submit.run_labels(config))
        JobFolder(settings.jobs_dir, job.id).write_config(
            data, submit.scan_totals(config, svc.catalog)
        )
        svc.runner.wake()
        return job.public()

    @app.get("/api/jobs", tags=["jobs"], summary="Every job, newest first", responses=errors(401))
    def jobs(caller: Caller = Depends(reader)) -> dict[str, Any]:
        return {"jobs": [j.public() for j in svc.store.all()]}

    @app.get(
        "/api/jobs/{job_id}",
        tags=["jobs"],
        summary="A job and each run's state and live metrics",
        responses=errors(401, 404, 422),
    )
    def job(job_id: int, caller: Caller = Depends(reader)) -> dict[str, Any]:
        return _job_snapshot(svc, _job_or_404(svc, job_id))

    @app.get(
        "/api/jobs/{job_id}/events",
        tags=["jobs"],
        summary="Server-sent events: `snapshot` (as GET /api/jobs/{id}) on every change,"
        " `end` when the job is over",
        response_class=StreamingResponse,
        responses={
            200: {"content": {"text/event-stream": {"schema": SSE_EVENT}}},
            **errors(401, 404, 422),
        },
    )
    async def events(
        job_id: int, request: Request, caller: Caller = Depends(reader)
    ) -> StreamingResponse:
        _job_or_404(svc, job_id)

        async def stream() -> AsyncIterator[str]:
            last, beat = None, time.monotonic()
            yield "retry: 2000\n\n"
            while True:
                current = _job_or_404(svc, job_id)
                snap = await run_in_threadpool(_job_snapshot, svc, current)
                text = json.dumps(snap, allow_nan=False, default=str)
                if text != last:
                    yield f"event: snapshot\ndata: {text}\n\n"
                    last, beat = text, time.monotonic()
                elif time.monotonic() - beat > SSE_KEEPALIVE_S:
                    yield ": keep-alive\n\n"
                    beat = time.monotonic()
                if current.state in FINAL:
                    yield "event: end\ndata: {}\n\n"
                    return
                if await request.is_disconnected():
                    return
                await asyncio.sleep(SSE_POLL_S)

        return StreamingResponse(
            stream(),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
        )

    @app.post(
        "/api/jobs/{job_id}/cancel",
        tags=["jobs"],
        summary="Cancel a queued or running job (its owner only)",
        responses=errors(401, 403, 404, 409, 422),
    )
    def cancel(job_id: int, caller: Caller = Depends(writer)) -> dict[str, Any]:
        job = _job_or_404(svc, job_id)
        if job.owner != caller.user:
            raise ApiError(403, f"job {job_id} belongs to {job.owner}")
        if job.state in FINAL:
            raise ApiError(409, f"job {job_id} is already {job.state}")
        cancelled = svc.runner.cancel(job_id)
        assert cancelled is not None
        return cancelled.public()

    @app.get(
        "/api/jobs/{job_id}/results.tar.gz",
        tags=["jobs"],
        summary="The job's results folder as a streamed .tar.gz",
        response_class=StreamingResponse,
        responses={
            200: {
                "content": {"application/gzip": {"schema": {"type": "string", "format": "binary"}}}
            },
            **errors(401, 404, 422),
        },
    )
    def download(job_id: int, caller: Caller = Depends(reader)) -> StreamingResponse:
        job = _job_or_404(svc, job_id)
        folder = JobFolder(settings.jobs_dir, job.id).results
        if not folder.is_dir():
            raise ApiError(404, f"job {job_id} has no results yet")
        name = f"job-{job.id}-results"
        return StreamingResponse(
            stream_tar_gz(folder, name),
            media_type="application/gzip",
            headers={"Content-Disposition": f'attachment; filename="{name}.tar.gz"'},
        )

    @app.get(
        "/api/me",
        tags=["session"],
        summary="Who you are, and the CSRF token of the browser session",
        responses=errors(401),
    )
    def me(request: Request) -> dict[str, Any]:
        caller = _caller(request)
        return {
            "user": caller.user,
            "via": caller.via,
            "csrf_token": _csrf(request) if caller.via != "token" else None,
            "reads": settings.reads,
        }


async def _small_body(request: Request) -> bytes:
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_JOB_BODY:
            raise ApiError(413, f"a job body is at most {MAX_JOB_BODY // 1024} KiB")
        chunks.append(chunk)
    return b"".join(chunks)


def _remove_tree(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# Pages


def _page_routes(app: FastAPI, svc: Service, templates: Environment) -> None:
    settings = svc.settings
    throttle = LoginThrottle()

    def page(request: Request, name: str, status: int = 200, **context: Any) -> HTMLResponse:
        caller = _caller(request)
        html = templates.get_template(name).render(
            user=caller.user,
            csrf=_csrf(request),
            reads=settings.reads,
            version=__version__,
            **context,
        )
        return HTMLResponse(html, status_code=status, headers=PAGE_HEADERS)

    def readable(request: Request) -> bool:
        return settings.reads == "open" or _caller(request).user is not None

    @app.get("/", include_in_schema=False)
    def index(request: Request) -> Response:
        if not readable(request):
            return RedirectResponse("/login", status_code=303)
        return page(request, "index.html")

    @app.get("/jobs/{job_id}", include_in_schema=False)
    def job_page(job_id: int, request: Request) -> Response:
        if not readable(request):
            return RedirectResponse("/login", status_code=303)
        job = _job_or_404(svc, job_id)
        return page(request, "job.html", job=job.public())

    @app.get("/login", include_in_schema=False)
    def login_form(request: Request) -> HTMLResponse:
        return page(request, "login.html")

    @app.post("/login", include_in_schema=False)
    async def login(request: Request) -> Response:
        form = await request.form(max_files=0, max_fields=4, max_part_size=4096)
        _check_csrf(request, _text(form.get("csrf_token")))
        user, password = _text(form.get("user")), _text(form.get("password"))
        client = request.client.host if request.client else "?"
        if throttle.blocked(client, user):
            return page(
                request,
                "login.html",
                status=429,
                error="too many failed logins: wait a few minutes",
            )
        ok = await run_in_threadpool(svc.credentials.check_password, user, password)
        if not ok:
            throttle.failed(client, user)
            return page(request, "login.html", status=401, error="wrong user name or password")
        throttle.succeeded(client, user)
        request.session.clear()
        request.session["user"] = user
        request.session["csrf"] = new_csrf_token()  # a new session gets a new token
        return RedirectResponse("/", status_code=303)

    @app.post("/logout", include_in_schema=False)
    async def logout(request: Request) -> Response:
        form = await request.form(max_files=0, max_fields=2, max_part_size=4096)
        _check_csrf(request, _text(form.get("csrf_token")))
        request.session.clear()
        return RedirectResponse("/login", status_code=303)

    @app.get("/jobs/{job_id}/results/{path:path}", include_in_schema=False)
    def results_file(job_id: int, path: str, request: Request) -> Response:
        if not readable(request):
            raise ApiError(401, "this service's reads are closed: log in first")
        job = _job_or_404(svc, job_id)
        root = JobFolder(settings.jobs_dir, job.id).results
        target = contained(root, path or f"{layout.REPORT_DIR}/index.html", "file")
        if target.is_dir():
            target = contained(root, f"{path.rstrip('/')}/index.html", "file")
        if not target.is_file():
            raise ApiError(404, f"no file {path!r} in job {job_id}'s results")
        media = mimetypes.guess_type(target.name)[0] or "application/octet-stream"
        return FileResponse(target, media_type=media, headers={"X-Content-Type-Options": "nosniff"})

    @app.get("/healthz", include_in_schema=False)
    def healthz() -> JSONResponse:
        return JSONResponse({"ok": True})


def _text(value: Any) -> str:
    return value if isinstance(value, str) else ""
