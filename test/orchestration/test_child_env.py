"""The environment a run's processes get, and the config keys around it (no processes)."""

from __future__ import annotations

from pathlib import Path

import pytest
from orchestrate_helpers import write_config

from slam_bench.errors import ConfigError
from slam_bench.orchestration.child_env import (
    NETWORK_INHERIT,
    PROFILE_ENV,
    child_env,
    widens_discovery,
)
from slam_bench.orchestration.config import load_config

USER_ENV = {
    "PATH": "/usr/bin",
    "HOME": "/root",
    "ROS_STATIC_PEERS": "192.0.2.7",
    "ROS_DISCOVERY_SERVER": "192.0.2.8:11811",
    "ROS_DOMAIN_ID": "0",
    "FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/wide.xml",
    "FASTDDS_BUILTIN_TRANSPORTS": "LARGE_DATA",
    "CYCLONEDDS_URI": "file:///etc/cyclone.xml",
    "ZENOH_ROUTER_CONFIG_URI": "/etc/z.json5",
    "RMW_FASTRTPS_USE_QOS_FROM_XML": "1",
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
}


def test_loopback_mode_scrubs_discovery_and_loads_the_loopback_profile(tmp_path: Path) -> None:
    env = child_env(USER_ENV, domain_id=42, extra={"MY_SETTING": "1"}, profile_dir=tmp_path)
    assert env["PATH"] == "/usr/bin" and env["HOME"] == "/root" and env["MY_SETTING"] == "1"
    assert env["ROS_DOMAIN_ID"] == "42"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert sorted(k for k in env if widens_discovery(k)) == sorted(
        ["ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", PROFILE_ENV]
    )
    profile = Path(env[PROFILE_ENV])
    assert profile.parent == tmp_path
    text = profile.read_text()
    assert "<useBuiltinTransports>false</useBuiltinTransports>" in text
    assert "<type>UDPv4</type>" in text and "SHM" not in text
    assert text.count("<address>127.0.0.1</address>") == 4  # whitelist and three locator lists
    assert "192.0.2" not in str(env)


def test_an_algorithm_env_cannot_put_discovery_back(tmp_path: Path) -> None:
    env = child_env(
        USER_ENV, domain_id=1, extra={"ROS_STATIC_PEERS": "192.0.2.9"}, profile_dir=tmp_path
    )
    assert "ROS_STATIC_PEERS" not in env


def test_another_rmw_keeps_localhost_discovery(tmp_path: Path) -> None:
    env = child_env(
        {**USER_ENV, "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, domain_id=3, profile_dir=tmp_path
    )
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and PROFILE_ENV not in env
    assert "CYCLONEDDS_URI" not in env


def test_inherit_mode_passes_the_environment_through(tmp_path: Path) -> None:
    env = child_env(USER_ENV, domain_id=5, network=NETWORK_INHERIT, profile_dir=tmp_path)
    assert env["ROS_STATIC_PEERS"] == "192.0.2.7" and env[PROFILE_ENV] == "/etc/wide.xml"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and env["ROS_DOMAIN_ID"] == "5"
    assert list(tmp_path.iterdir()) == []  # no profile written
    bare = child_env({"PATH": "/bin"}, domain_id=5, network=NETWORK_INHERIT)
    assert bare["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def _config(tmp_path: Path, **top: object) -> dict:
    (tmp_path / "seq.log").write_text("FLASER 0\n")
    return {
        **top,
        "sequences": [{"name": "s", "path": "seq.log"}],
        "algorithms": [
            {"name": "a", "builtin": "odom_slam", "env": {"ROS_STATIC_PEERS": "192.0.2.9"}}
        ],
    }


def test_config_rejects_discovery_variables_in_env_unless_network_inherit(tmp_path: Path) -> None:
    with pytest.raises(
        ConfigError,
        match=r"algorithms\[0\] \(a\)\.env\.ROS_STATIC_PEERS: DDS"
        r" discovery settings .*'network: inherit'",
    ):
        load_config(write_config(tmp_path, _config(tmp_path)))
    cfg = load_config(write_config(tmp_path, _config(tmp_path, network="inherit")))
    assert cfg.network == "inherit" and cfg.algorithms[0].env == {"ROS_STATIC_PEERS": "192.0.2.9"}
    with pytest.raises(ConfigError, match="network must be one of loopback, inherit"):
        load_config(write_config(tmp_path, _config(tmp_path, network="lan")))
