"""The `perturb:` mapping's checks: one-line errors naming the key path, level 0 inactive."""

from __future__ import annotations

import pytest

from slam_bench.datasets.perturb import spec
from slam_bench.errors import ConfigError


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (
            {"range_nosie": {"sigma": 0.1}},
            "perturb: unknown perturbation 'range_nosie' (did you mean 'range_noise'?)",
        ),
        ({"range_noise": {"sigma": -0.1}}, "perturb.range_noise.sigma: must be >= 0, got -0.1"),
        (
            {"beam_dropout": {"fraction": 1.5}},
            "perturb.beam_dropout.fraction: must be within [0, 1], got 1.5",
        ),
        (
            {"beam_dropout": {"fractoin": 0.5}},
            "perturb.beam_dropout: unknown parameter 'fractoin' (did you mean 'fraction'?)",
        ),
        (
            {"scan_drop": {"fraction": "lots"}},
            "perturb.scan_drop.fraction: expected a number, got 'lots'",
        ),
        (
            {"sector_dropout": {"sectors": 1.5}},
            "perturb.sector_dropout.sectors: expected an integer, got 1.5",
        ),
        ({"odometry": {"scale": -1}}, "perturb.odometry.scale: must be > -1, got -1"),
        ({"scan_jitter": 0.1}, "perturb.scan_jitter: expected a mapping of parameters, got 0.1"),
        ([1], "perturb: expected a mapping of perturbation type to parameters, got [1]"),
    ],
)
def test_errors_are_one_line(raw: object, message: str) -> None:
    with pytest.raises(ConfigError) as e:
        spec.parse(raw, "perturb")  # type: ignore[arg-type]
    assert str(e.value) == message
    assert "\n" not in str(e.value)


def test_level_zero_is_inactive_and_defaults_fill_in() -> None:
    assert not spec.parse({"range_noise": {}, "max_range": {"range_m": float("inf")}})
    s = spec.parse({"range_noise": {"sigma": 0.01}})
    assert s.canonical() == {"range_noise": {"relative": 0.0, "sigma": 0.01}}
