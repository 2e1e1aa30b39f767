"""Preparing a sequence: a recorded dataset folder with its reference and relations, and a
corrupt bag that becomes a reason rather than an exception."""

from __future__ import annotations

from pathlib import Path


def test_prepare_recorded_dataset_folder(tmp_path: Path, datasets_dir: Path) -> None:
    from slam_bench.orchestration.config import SequenceConfig
    from slam_bench.orchestration.prepare import prepare_sequence

    prep = prepare_sequence(SequenceConfig(name="intel", path=datasets_dir / "intel"), tmp_path)
    assert prep.error is None and prep.spec is not None
    assert prep.has_reference and prep.has_relations
    assert (prep.spec.reference or "").endswith("intel-reference.tum")
    assert (prep.spec.relations or "").endswith("intel.relations")
    names = {Path(s["path"]).name: s["sha256"] for s in prep.sources}
    assert {"intel-odom.clf", "intel-reference.tum", "intel.relations"} <= set(names)
    sums = (datasets_dir / "SHA256SUMS").read_text()
    assert names["intel-odom.clf"] in sums


def test_prepare_corrupt_bag_is_a_reason_not_an_exception(tmp_path: Path) -> None:
    from slam_bench.orchestration.config import SequenceConfig
    from slam_bench.orchestration.prepare import prepare_sequence

    bag = tmp_path / "broken.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 40)
    prep = prepare_sequence(SequenceConfig(name="broken", path=bag), tmp_path)
    assert prep.spec is None and prep.error and "\n" not in prep.error
    assert "broken.bag" in prep.error


def test_prepare_counts_the_scans_for_the_live_progress(tmp_path: Path) -> None:
    from slam_bench.orchestration.config import SequenceConfig
    from slam_bench.orchestration.prepare import prepare_sequence

    stamps = [100.0 + 0.5 * k for k in range(81)]  # 40 s of FLASER scans at 2 Hz
    ranges = " ".join(["2.0"] * 181)
    log = tmp_path / "walk.clf"
    log.write_text(
        "".join(
            f"FLASER 181 {ranges} {0.01 * k} 0 0 {0.01 * k} 0 0 {t:.6f} h {t:.6f}\n"
            for k, t in enumerate(stamps)
        )
    )
    prep = prepare_sequence(SequenceConfig(name="walk", path=log), tmp_path)
    assert prep.error is None and prep.scan_stamps == stamps
    assert prep.window_totals(0.0, None) == (81, 40.0)
    assert prep.window_totals(10.0, 20.0) == (41, 20.0)  # stamps 110 .. 130 s
    assert prep.window_totals(1e9, None) == (0, 0.0)  # a window past the end plays nothing
