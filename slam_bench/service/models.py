"""The JSON API's answers as pydantic models, so that the OpenAPI document describes every body
a client can get (and Schemathesis checks each reply against it).

A sequence is described by library.SequenceInfo itself (a dataclass, which pydantic reads as
it is); a run's row of a snapshot is live.snapshot's, whose keys depend on the run's state, so
its model names the keys it may have and lets a new one through.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from slam_bench.service.jobs_db import Job
from slam_bench.service.library import SequenceInfo

__all__ = [
    "AlgorithmView",
    "Algorithms",
    "JobLinks",
    "JobSnapshot",
    "JobView",
    "Jobs",
    "Me",
    "RunView",
    "Sequences",
]


class Sequences(BaseModel):
    sequences: list[SequenceInfo] = Field(
        description="The library's sequences, then the caller's own uploads"
    )


class AlgorithmView(BaseModel):
    name: str
    kind: str = Field(description="builtin (a built-in SLAM) or command (configured here)")


class Algorithms(BaseModel):
    algorithms: list[AlgorithmView]


class JobView(BaseModel):
    """A job as a client sees it (its process id is the server's business)."""

    id: int
    owner: str
    created: float = Field(description="Unix time")
    state: str = Field(description="queued, running, cancelling, done, failed or cancelled")
    runs: int = Field(description="Runs in the job's matrix")
    not_run: int = Field(description="Runs that never ran (set when the job ends)")
    started: float | None
    finished: float | None
    exit_code: int | None = Field(description="The orchestrator's, once it has ended")
    message: str | None
    resumed: bool = Field(description="Resumed after the server was restarted")

    @classmethod
    def of(cls, job: Job) -> JobView:
        return cls(
            id=job.id,
            owner=job.owner,
            created=job.created,
            state=job.state,
            runs=len(job.runs),
            not_run=len(job.not_run),
            started=job.started,
            finished=job.finished,
            exit_code=job.exit_code,
            message=job.message,
            resumed=job.attempts > 1,
        )


class Jobs(BaseModel):
    jobs: list[JobView] = Field(description="Newest first")


class JobLinks(JobView):
    report: str | None = Field(description="The report's page, once it is written")
    download: str = Field(description="The results folder as a .tar.gz")


class RunView(BaseModel):
    """One run of a job: always `run` and `state`; the other keys as its state has them."""

    model_config = ConfigDict(extra="allow")

    run: str = Field(description="sequence/algorithm/run-k")
    state: str | None = Field(
        description="pending, running, ok, failed, timeout, cancelled or not_run"
    )
    reason: str | None = None
    reused: bool | None = None
    wall_time_s: float | None = None
    ate_rmse: float | None = None
    occupied_proportion: float | None = None
    scans_processed: int | None = None
    domain: int | None = Field(None, description="ROS_DOMAIN_ID, while it runs")
    player_state: str | None = None
    scans_sent: int | None = None
    last_stamp: float | None = Field(None, description="stamp of the last scan sent")
    maps: int | None = None
    map_update_rate: float | None = None
    sim_time: float | None = None
    progress: float | None = Field(None, description="0..1 of the sequence's scans sent")


class JobSnapshot(BaseModel):
    job: JobLinks
    runs: list[RunView]
    finished_runs: int
    not_run: int
    total_runs: int


class Me(BaseModel):
    user: str | None
    via: str | None = Field(description="token, session, or null: nobody")
    csrf_token: str | None = Field(
        description="What a browser session's changes must send as X-CSRF-Token"
    )
    reads: str = Field(description="open: anyone may read; closed: log in first")
