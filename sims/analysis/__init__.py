"""Analyses of runs: modal analysis, sweeps, run and point metrics, ISO 2631 comfort."""
