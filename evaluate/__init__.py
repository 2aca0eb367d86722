"""Evaluation scripts: benchmarks now; paper reproduction and sim-to-real comparisons later."""
