"""Perturbations of a sequence's decoded events (issue 29 item 1; docs/perturbations.md).

The player owns the stream, so a noisier laser, a worse odometry or a late stamp is a function
on the events it is about to publish, not a copy of the bag. Each perturbation is a small
vectorised numpy function on one LaserScan or OdomSample; `spec.py` parses and checks the
`perturb:` mapping, `stream.py` applies it with a per-run RNG seeded from (seed, iteration).
"""
