"""Trajectory and map metrics on plain arrays (the paper's section on quality)."""
