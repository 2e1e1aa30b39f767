"""The environment of every process a run starts: what keeps its DDS traffic on this machine.

`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` alone is not enough. Variables a user may have set
for other work widen discovery again (`ROS_STATIC_PEERS` sent DDS packets out of the external
interface; a discovery server, a DDS profile file or vendor settings do the same), and Fast DDS
in LOCALHOST mode still binds sockets on every interface (docs/performance.md). So in the default
network mode, `loopback`:

- every variable that configures discovery or the DDS vendors is removed (DISCOVERY_VARIABLES,
  DISCOVERY_PREFIXES), from the inherited environment and from an algorithm's `env:` (config.py
  rejects those there);
- Fast DDS gets a generated XML profile (FASTRTPS_DEFAULT_PROFILES_FILE; Fast DDS 2.14 ignores
  the FASTDDS_ spelling) with one UDPv4 transport whitelisted to 127.0.0.1, no multicast, and
  the initial peer 127.0.0.1; with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, because in
  LOCALHOST mode rmw_fastrtps adds its own transports and peers over the profile's. Measured
  here: every UDP socket of the run's processes binds 127.0.0.1, and nothing is put in /dev/shm
  (no shared-memory transport, so a killed process leaves no segments). It costs a little
  per-scan latency and makes large maps reach late subscribers faster than shared memory
  does (docs/performance.md).
- With another RMW than Fast DDS the profile does not apply and LOCALHOST is kept, which that
  RMW enforces itself.

`network: inherit` in the config passes the environment through unchanged (only
ROS_AUTOMATIC_DISCOVERY_RANGE defaults to LOCALHOST), for SLAMs that must reach other hosts.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

NETWORK_LOOPBACK = "loopback"
NETWORK_INHERIT = "inherit"
NETWORK_MODES = (NETWORK_LOOPBACK, NETWORK_INHERIT)

DISCOVERY_VARIABLES = frozenset(
    {
        "ROS_STATIC_PEERS",
        "ROS_DISCOVERY_SERVER",
        "ROS_SUPER_CLIENT",
        "ROS_LOCALHOST_ONLY",
        "ROS_AUTOMATIC_DISCOVERY_RANGE",
        "ROS_DOMAIN_ID",
    }
)
# Vendor settings: Fast DDS (profiles, environment file, builtin transports, discovery),
# Cyclone DDS (CYCLONEDDS_URI), RTI Connext (NDDS_DISCOVERY_PEERS, NDDS_QOS_PROFILES),
# OpenSplice, GurumDDS, Zenoh (router and session configuration).
DISCOVERY_PREFIXES = (
    "FASTDDS_",
    "FASTRTPS_",
    "RMW_FASTRTPS_",
    "CYCLONEDDS_",
    "NDDS_",
    "CONNEXTDDS_",
    "RTI_",
    "OSPL_",
    "GURUMDDS_",
    "ZENOH_",
    "RMW_ZENOH_",
)
FASTDDS_RMWS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
PROFILE_NAME = "fastdds-loopback.xml"
# Participants a peer probes per initial peer address (Fast DDS default 4): a run has four
# harness-side processes plus the SLAM's, and a SLAM may start several.
MAX_INITIAL_PEERS_RANGE = 32

_LOCATOR = "<locator><udpv4><address>127.0.0.1</address></udpv4></locator>"
FASTDDS_PROFILE = f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- slam_bench: DDS traffic of a benchmark run stays on 127.0.0.1 (orchestration/child_env.py)
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>slam_bench_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>{MAX_INITIAL_PEERS_RANGE}</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="slam_bench_loopback" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>slam_bench_udp_loopback</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <metatrafficUnicastLocatorList>{_LOCATOR}</metatrafficUnicastLocatorList>
        <initialPeersList>{_LOCATOR}</initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>{_LOCATOR}</defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
"""


def widens_discovery(name: str) -> bool:
    """True for a variable that could make DDS talk beyond this machine (or pick its peers)."""
    return name in DISCOVERY_VARIABLES or name.startswith(DISCOVERY_PREFIXES)


def write_fastdds_profile(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / PROFILE_NAME
    path.write_text(FASTDDS_PROFILE, encoding="utf-8")
    return path


def child_env(
    base: Mapping[str, str],
    *,
    domain_id: int,
    network: str = NETWORK_LOOPBACK,
    extra: Mapping[str, str] | None = None,
    profile_dir: Path | None = None,
) -> dict[str, str]:
    """The environment for one run's processes: `base` (the orchestrator's) scrubbed, `extra`
    (an algorithm's env:) on top, the domain and discovery settings last so nothing overrides
    them. `profile_dir` is where the Fast DDS profile is written (the run's logs folder)."""
    if network not in NETWORK_MODES:
        raise ValueError(f"network mode {network!r} is not one of {NETWORK_MODES}")
    loopback = network == NETWORK_LOOPBACK
    env = {k: v for k, v in base.items() if not (loopback and widens_discovery(k))}
    for k, v in (extra or {}).items():
        if loopback and widens_discovery(k):
            continue  # config.py rejects these; a spec built in code must not slip them in
        env[str(k)] = str(v)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    if not loopback:
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        return env
    if env.get("RMW_IMPLEMENTATION", "") in FASTDDS_RMWS and profile_dir is not None:
        env[PROFILE_ENV] = str(write_fastdds_profile(profile_dir))
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def scrubbed(base: Mapping[str, str] | None = None) -> list[str]:
    """Names of the variables loopback mode removes from `base` (default: os.environ)."""
    return sorted(k for k in (os.environ if base is None else base) if widens_discovery(k))
