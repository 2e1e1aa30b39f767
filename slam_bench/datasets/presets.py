"""Named topic/frame layouts of known datasets (docs/inputs.md §3: MIT Stata is a known preset).

A preset only fills in options the caller left unset; explicit arguments always win.
"""

from __future__ import annotations

from dataclasses import dataclass

from slam_bench.errors import ConfigError


@dataclass(frozen=True)
class Preset:
    """Where a layout keeps its laser and odometry.

    Odometry comes from the tf chain odom_frame -> base_frame when it is in the bag, else
    from `odom_topic` (nav_msgs/Odometry) as a fallback.
    """

    name: str
    scan_topic: str | None = None
    odom_topic: str | None = None
    odom_frame: str | None = None
    base_frame: str | None = None
    laser_frame: str | None = None


PRESETS: dict[str, Preset] = {
    # MIT Stata Center (PR2, Hokuyo UTM-30LX), as in Filatov et al. 2017.
    "mit_stata": Preset(
        name="mit_stata",
        scan_topic="/base_scan",
        odom_topic="/base_odometry/odom",
        odom_frame="odom_combined",
        base_frame="base_link",
        laser_frame="base_laser_link",
    ),
}


def get_preset(name: str) -> Preset:
    """The preset called `name`; unknown names are a configuration error listing the known ones."""
    try:
        return PRESETS[name]
    except KeyError:
        known = ", ".join(sorted(PRESETS))
        raise ConfigError(f"unknown dataset preset {name!r} (known: {known})") from None
