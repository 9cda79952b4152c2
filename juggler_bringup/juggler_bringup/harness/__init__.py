"""Simulator-driven harnesses: the laws and controllers closed around an ideal or MuJoCo plant
without ROS (gain studies, sweeps, benchmarks). They import every side of the graph, so they
live here with the experiments, not in the packages they exercise."""
