"""Matrix expansion: one entry per (sequence, algorithm, iteration), the config hash that
--resume compares, and the failed result of a run that cannot start."""

from __future__ import annotations

from pathlib import Path

import pytest
from config_docs import base_doc, write

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.matrix import UNASSIGNED_DOMAIN, expand, failed_result
from slam_bench.orchestration.prepare import PreparedSequence
from slam_bench.orchestration.run_spec import RunSpec, SequenceSpec

pytestmark = pytest.mark.usefixtures("no_domain_base_env")


def test_matrix_expansion_and_hash(tmp_path: Path) -> None:
    cfg = load_config(write(tmp_path, base_doc(tmp_path)))
    seq = SequenceSpec(
        name="rec",
        path=str(tmp_path / "seq.bag"),
        input_sha256={str(tmp_path / "seq.bag"): "a" * 64},
    )
    prepared = {"rec": PreparedSequence(name="rec", spec=seq)}
    entries = expand(cfg, prepared, tmp_path / "out")
    assert [e.key for e in entries] == [
        ("rec", "odom", 1),
        ("rec", "odom", 2),
        ("rec", "faulty", 1),
        ("rec", "faulty", 2),
    ]
    first = entries[0].spec
    assert first.output_dir == str(tmp_path / "out" / "rec" / "odom" / "run-1")
    assert first.domain_id == UNASSIGNED_DOMAIN and first.seed == 1
    assert entries[0].spec.config_hash == entries[1].spec.config_hash
    assert entries[0].spec.config_hash != entries[2].spec.config_hash
    # Changing an input's content, or an algorithm parameter, changes the hash; jobs does not.
    seq2 = SequenceSpec(name="rec", path=seq.path, input_sha256={seq.path: "b" * 64})
    other = expand(cfg, {"rec": PreparedSequence(name="rec", spec=seq2)}, tmp_path / "out")
    assert other[0].spec.config_hash != first.config_hash
    assert (
        expand(cfg.with_overrides(jobs=1), prepared, tmp_path)[0].spec.config_hash
        == first.config_hash
    )
    doc = base_doc(tmp_path)
    doc["algorithms"][0]["parameters"] = {"resolution": 0.1}
    cfg3 = load_config(write(tmp_path, doc, "b.yaml"))
    assert expand(cfg3, prepared, tmp_path)[0].spec.config_hash != first.config_hash


def test_failed_result_names_the_run(tmp_path: Path) -> None:
    cfg = load_config(write(tmp_path, base_doc(tmp_path)))
    prepared = {"rec": PreparedSequence(name="rec", spec=None, error="seq.bag: not a bag")}
    entry = expand(cfg, prepared, tmp_path)[0]
    assert entry.error == "seq.bag: not a bag"
    r = failed_result(entry.spec, "x")
    assert (r.sequence, r.algorithm, r.iteration, r.status) == ("rec", "odom", 1, "failed")


PINNED_CONFIG = """\
rate: 2
metrics:
  ate: {alignment: none, max_gap_s: 2}
  rpe: {delta: 1}
sequences:
  - name: rec
    path: seq.bag
    topics: {scan: /base_scan, odom: /odom}
    frames: {base: base_link}
    start_offset: 1
    duration: 30
  - name: syn
    synthetic: {length: 20, seed: 4}
algorithms:
  - odom_slam
  - name: tiny
    builtin: tiny_slam
    parameters: {resolution: 0.05, ns: {beams: [1, 2]}}
    remappings: {/scan: /base_scan}
    pose: {topic: /p, type: PoseStamped}
    map_topic: /m
    env: {A: 1, B: true}
    final_trajectory_topic: /t
"""


def test_the_config_hash_of_a_config_is_pinned(tmp_path: Path) -> None:
    """--resume compares these hashes with those in results folders already written: the same
    config must give the same hash as every release before (a change here breaks --resume)."""
    (tmp_path / "seq.bag").write_bytes(b"")
    (tmp_path / "bench.yaml").write_text(PINNED_CONFIG)
    cfg = load_config(tmp_path / "bench.yaml")
    rec = SequenceSpec(name="rec", path="x", input_sha256={"x": "a" * 64})
    syn = SequenceSpec(name="syn", path="y", input_sha256={"y": "b" * 64})
    prepared = {n: PreparedSequence(name=n, spec=s) for n, s in (("rec", rec), ("syn", syn))}
    hashes = {e.key[:2]: e.spec.config_hash[:16] for e in expand(cfg, prepared, tmp_path)}
    assert hashes == {
        ("rec", "odom_slam"): "6e39a2854b893061",
        ("rec", "tiny"): "0eaa4709ac584e7a",
        ("syn", "odom_slam"): "801bf004ea23b293",
        ("syn", "tiny"): "a2242f0dfd47df6a",
    }


def test_a_perturbation_is_in_the_hash_and_the_spec(tmp_path: Path) -> None:
    """perturb: changes the hash (a perturbed run is not the clean one for --resume) and rides
    on the run's sequence spec into run.json; level 0 is the clean run, hash and all."""
    seq = SequenceSpec(name="rec", path="x", input_sha256={"x": "a" * 64})
    prepared = {"rec": PreparedSequence(name="rec", spec=seq)}

    def first(perturb: dict | None, name: str) -> RunSpec:
        doc = base_doc(tmp_path)
        if perturb is not None:
            doc["sequences"][0]["perturb"] = perturb
        return expand(load_config(write(tmp_path, doc, name)), prepared, tmp_path)[0].spec

    clean, zero = first(None, "a.yaml"), first({"range_noise": {"sigma": 0}}, "b.yaml")
    noisy = first({"range_noise": {"sigma": 0.02}}, "c.yaml")
    assert clean.config_hash == zero.config_hash and zero.sequence.perturb == {}
    assert noisy.config_hash != clean.config_hash
    assert noisy.sequence.perturb == {"range_noise": {"relative": 0.0, "sigma": 0.02}}
    assert noisy.to_dict()["sequence"]["perturb"] == noisy.sequence.perturb
