"""The JSON API's jobs: submit, list, watch (a snapshot, or server-sent events), cancel, and
download the results."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from typing import Any

from fastapi import APIRouter, Depends, Request
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.results import layout
from slam_bench.service import submit
from slam_bench.service.archive import stream_tar_gz
from slam_bench.service.context import Caller, Service, job_or_404, reader, service, writer
from slam_bench.service.errors import ApiError, errors
from slam_bench.service.job_request import JOB_BODY
from slam_bench.service.jobs_db import FINAL, Job
from slam_bench.service.live import snapshot
from slam_bench.service.models import JobLinks, Jobs, JobSnapshot, JobView
from slam_bench.service.runner import JobFolder

__all__ = ["job_snapshot", "router"]

MAX_JOB_BODY = 1 << 20  # a job is a config mapping: 1 MiB is plenty
SSE_POLL_S = 0.5
SSE_KEEPALIVE_S = 15.0
SSE_EVENT = {  # one event of the stream (its `retry:` line sets no event)
    "type": "object",
    "required": ["event", "data"],
    "properties": {
        "event": {"type": "string", "enum": ["snapshot", "end"]},
        "data": {"type": "string", "description": "JSON: a snapshot as GET /api/jobs/{id}, or {}"},
    },
}
YAML_TYPES = ("application/yaml", "application/x-yaml", "text/yaml")

router = APIRouter(prefix="/api/jobs", tags=["jobs"])


def job_snapshot(svc: Service, job: Job) -> dict[str, Any]:
    """The job with its links, and each run's state and live metrics (live.snapshot)."""
    folder = JobFolder(svc.settings.jobs_dir, job.id)
    report = folder.results / layout.REPORT_DIR / "index.html"
    info = JobLinks(
        **JobView.of(job).model_dump(),
        report=f"/jobs/{job.id}/results/{layout.REPORT_DIR}/index.html"
        if report.is_file()
        else None,
        download=f"/api/jobs/{job.id}/results.tar.gz",
    )
    return snapshot(
        info.model_dump(),
        job.runs,
        folder.results,
        folder.tmp,
        svc.runner.monitor_log(job.id),
        running=job.state not in FINAL,
        scans=folder.scan_totals(),
    )


@router.post(
    "",
    status_code=201,
    summary="Submit a job: a benchmark config (JSON, or YAML as application/yaml)",
    description="The keys of a config file (sequences, algorithms, iterations, jobs,"
    " rate, limits, metrics), checked by the config file's own loader. Paths name"
    " `library/NAME` or `uploads/NAME`; algorithms are built-ins or configured"
    " commands by name.",
    openapi_extra={"requestBody": JOB_BODY},
    responses=errors(400, 401, 403, 413, 422),
)
async def submit_job(
    request: Request, caller: Caller = Depends(writer), svc: Service = Depends(service)
) -> JobView:
    assert caller.user is not None
    settings = svc.settings
    body = await _small_body(request)
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype in YAML_TYPES:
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
    JobFolder(settings.jobs_dir, job.id).write_config(data, submit.scan_totals(config, svc.catalog))
    svc.runner.wake()
    return JobView.of(job)


@router.get("", summary="Every job, newest first", responses=errors(401))
def jobs(caller: Caller = Depends(reader), svc: Service = Depends(service)) -> Jobs:
    return Jobs(jobs=[JobView.of(j) for j in svc.store.all()])


@router.get(
    "/{job_id}",
    summary="A job and each run's state and live metrics",
    response_model=JobSnapshot,
    response_model_exclude_unset=True,  # a run's row has the keys of its state only
    responses=errors(401, 404, 422),
)
def job(
    job_id: int, caller: Caller = Depends(reader), svc: Service = Depends(service)
) -> dict[str, Any]:
    return job_snapshot(svc, job_or_404(svc, job_id))


@router.get(
    "/{job_id}/events",
    summary="Server-sent events: `snapshot` (as GET /api/jobs/{id}) on every change,"
    " `end` when the job is over",
    response_class=StreamingResponse,
    responses={
        200: {"content": {"text/event-stream": {"schema": SSE_EVENT}}},
        **errors(401, 404, 422),
    },
)
async def events(
    job_id: int,
    request: Request,
    caller: Caller = Depends(reader),
    svc: Service = Depends(service),
) -> StreamingResponse:
    job_or_404(svc, job_id)

    async def stream() -> AsyncIterator[str]:
        last, beat = None, time.monotonic()
        yield "retry: 2000\n\n"
        while True:
            current = job_or_404(svc, job_id)
            snap = await run_in_threadpool(job_snapshot, svc, current)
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


@router.post(
    "/{job_id}/cancel",
    summary="Cancel a queued or running job (its owner only)",
    responses=errors(401, 403, 404, 409, 422),
)
def cancel(
    job_id: int, caller: Caller = Depends(writer), svc: Service = Depends(service)
) -> JobView:
    job = job_or_404(svc, job_id)
    if job.owner != caller.user:
        raise ApiError(403, f"job {job_id} belongs to {job.owner}")
    if job.state in FINAL:
        raise ApiError(409, f"job {job_id} is already {job.state}")
    cancelled = svc.runner.cancel(job_id)
    assert cancelled is not None
    return JobView.of(cancelled)


@router.get(
    "/{job_id}/results.tar.gz",
    summary="The job's results folder as a streamed .tar.gz",
    response_class=StreamingResponse,
    responses={
        200: {"content": {"application/gzip": {"schema": {"type": "string", "format": "binary"}}}},
        **errors(401, 404, 422),
    },
)
def download(
    job_id: int, caller: Caller = Depends(reader), svc: Service = Depends(service)
) -> StreamingResponse:
    job = job_or_404(svc, job_id)
    folder = JobFolder(svc.settings.jobs_dir, job.id).results
    if not folder.is_dir():
        raise ApiError(404, f"job {job_id} has no results yet")
    name = f"job-{job.id}-results"
    return StreamingResponse(
        stream_tar_gz(folder, name),
        media_type="application/gzip",
        headers={"Content-Disposition": f'attachment; filename="{name}.tar.gz"'},
    )


async def _small_body(request: Request) -> bytes:
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_JOB_BODY:
            raise ApiError(413, f"a job body is at most {MAX_JOB_BODY // 1024} KiB")
        chunks.append(chunk)
    return b"".join(chunks)
