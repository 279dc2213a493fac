"""Sweeps and Monte Carlo (``tuning``), the chattering study, the damping fit to the paper's
overshoot (``damping_fit``), and the benchmarks (``bench``, ``graph_bench``, ``lawn_bench``,
``monitor_bench``).
"""
