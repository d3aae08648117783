"""Studies on the reference simulator: sweeps, Monte Carlo robustness, the mechanism study.
"""
