"""The ASGI application: the JSON API (OpenAPI at /openapi.json, pages at /docs) and the pages.

Every change (upload, submit, cancel) needs a caller: an API token (`Authorization: Bearer`)
or a logged-in browser session, whose requests must also carry the session's CSRF token (the
`X-CSRF-Token` header the pages' scripts send, or the `csrf_token` field of the login and
logout forms). Reads are open or need a caller, as `reads:` in DIR/service.yaml says. The
routes are the routers of api_library.py, api_jobs.py, api_session.py and pages.py.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool
from starlette.middleware.sessions import SessionMiddleware

from slam_bench import __version__
from slam_bench.service import api_jobs, api_library, api_session, pages
from slam_bench.service.auth import Credentials, LoginThrottle, session_key
from slam_bench.service.context import Service
from slam_bench.service.errors import install_error_handlers
from slam_bench.service.job_request import add_schemas
from slam_bench.service.jobs_db import JobStore
from slam_bench.service.library import Catalog
from slam_bench.service.runner import Runner
from slam_bench.service.settings import ServiceSettings
from slam_bench.service.uploads import clear_staging

__all__ = ["create_app"]

HERE = Path(__file__).resolve().parent
SESSION_COOKIE = "slam_bench_session"
SESSION_AGE_S = 12 * 3600
TITLE = "slam_bench testing service"
DESCRIPTION = (
    "Submit 2D laser SLAM benchmarks, watch them live, read their reports. Changes need"
    " `Authorization: Bearer TOKEN` (or a logged-in browser session with its CSRF token);"
    ' errors are `{"error": "..."}`.'
)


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
        LoginThrottle(),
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

    app = FastAPI(title=TITLE, version=__version__, lifespan=lifespan, description=DESCRIPTION)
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
    for module in (api_library, api_jobs, api_session, pages):
        app.include_router(module.router)

    def openapi() -> dict[str, Any]:
        """FastAPI's document, with the schema of a job's body (job_request.py)."""
        if app.openapi_schema is None:
            app.openapi_schema = add_schemas(
                get_openapi(
                    title=app.title,
                    version=app.version,
                    description=app.description,
                    routes=app.routes,
                )
            )
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
    return app
