"""Baselines of the paper (Sec. V): B1 with test-time shifts as QP bounds, B2 (the regressor
through the runtime), B3 (a per-pose CVAE replanned every 50 ms), B4 (test-time
re-optimisation of 16 whole-body QP trajectories)."""
