"""Cartographer-family graph SLAM (Hess et al. 2016): see slam.py for what it follows."""

from slam_bench.slam.cartographer.params import DEFAULTS, CartographerParams
from slam_bench.slam.cartographer.slam import CartographerSlam

__all__ = ["DEFAULTS", "CartographerParams", "CartographerSlam"]
