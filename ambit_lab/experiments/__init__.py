"""Experiments (paper Sec. V): scales, metrics and the runners that write results/."""
