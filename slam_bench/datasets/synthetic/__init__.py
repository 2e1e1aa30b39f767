"""The synthetic Stata-like sequence: seeded office floor, PR2-like tour, UTM-30LX-like laser.

    from slam_bench.datasets.synthetic import SyntheticOptions, generate
    out = generate("data/synth", SyntheticOptions.from_dict({"seed": 1, "length": 100}))
    out.bag, out.ground_truth_tum, out.floorplan_yaml, out.floorplan_pgm

Modules: options (what determines the bytes), floorplan + clutter (the world), tour +
trajectory (where and how the robot drives), laser, odometry, bag_writer, map_image, and
generator (wires them, caches by options).
"""

from slam_bench.datasets.synthetic.generator import SyntheticOutput, build_world, generate
from slam_bench.datasets.synthetic.options import SyntheticOptions

__all__ = ["SyntheticOptions", "SyntheticOutput", "build_world", "generate"]
