"""The job body's statement in the OpenAPI document (service/job_request.py) against the config
it describes: the same keys, and the configs a job may be are bodies it calls valid."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
from pydantic import TypeAdapter, ValidationError
from service_fixture import client_for, make_data

from slam_bench.core.safe_yaml import load_yaml
from slam_bench.errors import ConfigError
from slam_bench.orchestration.config_schema import BenchmarkConfig, SequenceConfig
from slam_bench.orchestration.run_spec import Limits
from slam_bench.protocol import METRIC_SECTIONS
from slam_bench.service import job_request
from slam_bench.service.submit import SERVICE_KEYS

REPO = Path(__file__).resolve().parents[2]
BODY = TypeAdapter(job_request.JobRequest)


def _keys(typed_dict: Any) -> set[str]:
    return set(typed_dict.__annotations__)


def test_the_statement_has_the_configs_keys_less_the_services() -> None:
    assert _keys(job_request.JobRequest) == set(BenchmarkConfig.model_fields) - set(SERVICE_KEYS)
    assert _keys(job_request.SequenceRequest) == set(SequenceConfig.model_fields)
    assert _keys(job_request.LimitsRequest) == {f.name for f in dataclasses.fields(Limits)}
    assert _keys(job_request.Metrics) == set(METRIC_SECTIONS)


@pytest.mark.parametrize("name", ["default.yaml", "long-tour.yaml"])
def test_a_shipped_config_is_a_valid_body(name: str) -> None:
    path = REPO / "config" / name
    doc = load_yaml(path.read_text(), str(path), ConfigError)
    for key in SERVICE_KEYS:
        doc.pop(key, None)
    BODY.validate_python(doc)


def test_what_it_calls_invalid_is_refused() -> None:
    ok = {"sequences": [{"name": "s", "synthetic": {"length": 5}}], "algorithms": ["odom_slam"]}
    BODY.validate_python(ok)
    for bad in (
        {**ok, "iterations": 0},
        {**ok, "executor": "dask"},
        {**ok, "sequences": [{"name": "a/b", "synthetic": {}}]},
        {**ok, "algorithms": [{"name": "x", "command": ["sh"]}]},
        {**ok, "limits": {"wall_timeout_s": 0}},
        {**ok, "metrics": {"ate": {"alignment": "best"}}},
    ):
        with pytest.raises(ValidationError):
            BODY.validate_python(bad)


def test_the_document_states_every_body(tmp_path: Path) -> None:
    """Each operation's request body and each answer's body has a schema in the document."""
    with client_for(make_data(tmp_path)) as c:
        doc = c.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    for path, operations in doc["paths"].items():
        for method, op in operations.items():
            for status, answer in op["responses"].items():
                for media, content in answer.get("content", {}).items():
                    schema = content.get("schema")
                    assert schema, (method, path, status, media)
                    ref = schema.get("$ref", "")
                    assert not ref or ref.rsplit("/", 1)[-1] in schemas, ref
            if method == "post" and path in ("/api/jobs", "/api/uploads"):
                assert op["requestBody"]["content"], path
    body = doc["paths"]["/api/jobs"]["post"]["requestBody"]["content"]["application/json"]
    assert body["schema"] == {"$ref": "#/components/schemas/JobRequest"}
    assert schemas["JobRequest"]["required"] == ["sequences", "algorithms"]
    job = doc["paths"]["/api/jobs/{job_id}"]["get"]["responses"]["200"]["content"]
    assert job["application/json"]["schema"] == {"$ref": "#/components/schemas/JobSnapshot"}
