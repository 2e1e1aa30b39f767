"""The JSON API's library: the sequences a job may name, the algorithms it may run, uploads."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from fastapi import APIRouter, Depends, Request
from starlette.concurrency import run_in_threadpool

from slam_bench.orchestration.builtins import BUILTINS
from slam_bench.service.context import Caller, Service, reader, service, writer
from slam_bench.service.errors import ApiError, errors
from slam_bench.service.library import SequenceInfo
from slam_bench.service.models import Algorithms, AlgorithmView, Sequences
from slam_bench.service.uploads import StreamingForm, accept_upload, check_free_space, new_staging

__all__ = ["router"]

FORM_SLACK = 1 << 16  # multipart boundaries and the small text fields beside the files
DIGITS = re.compile(r"[0-9]+")  # str.isdigit also takes digits such as '²'
# The upload is streamed to disk by StreamingForm, not parsed by FastAPI: its body is stated
# here for the document.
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

router = APIRouter(prefix="/api", tags=["library"])


@router.get(
    "/sequences",
    summary="The sequence library and your own uploads",
    responses=errors(401),
)
def sequences(caller: Caller = Depends(reader), svc: Service = Depends(service)) -> Sequences:
    return Sequences(sequences=svc.catalog.entries(caller.user))


@router.get(
    "/algorithms",
    summary="The built-in SLAMs and the configured commands",
    responses=errors(401),
)
def algorithms(caller: Caller = Depends(reader), svc: Service = Depends(service)) -> Algorithms:
    out = [AlgorithmView(name=n, kind="builtin") for n in BUILTINS]
    out += [AlgorithmView(name=a["name"], kind="command") for a in svc.settings.algorithms]
    return Algorithms(algorithms=out)


@router.post(
    "/uploads",
    status_code=201,
    summary="Upload a sequence (multipart: name, log, optional reference, relations)",
    description="`log` is a ROS 1 bag, a ROS 2 bag file (sqlite3 or MCAP), a CARMEN"
    " log (gzip too) or a tar/tar.gz/zip of a ROS 2 bag folder, recognised by content."
    " It is streamed to disk and read through by slam_bench's readers before it is"
    " accepted.",
    responses=errors(400, 401, 403, 411, 413, 422, 507),
    openapi_extra={"requestBody": UPLOAD_BODY},
)
async def upload(
    request: Request, caller: Caller = Depends(writer), svc: Service = Depends(service)
) -> SequenceInfo:
    assert caller.user is not None
    settings = svc.settings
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
        form = StreamingForm(request.headers.get("content-type", ""), staging, limit + FORM_SLACK)
        async for chunk in request.stream():
            form.feed(chunk)
        staged = form.finish()
        return await run_in_threadpool(accept_upload, staged, caller.user, svc.catalog, limit)
    finally:
        if form is not None:
            form.close()
        await run_in_threadpool(_remove_tree, staging)


def _remove_tree(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)
