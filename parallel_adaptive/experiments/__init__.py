"""Experiments: the paper's comparison (its Section 4) and robustness campaigns.

:mod:`~parallel_adaptive.experiments.reproduce` runs the paper's scenarios with each
controller and writes the runs, the figures and the metrics table;
:mod:`~parallel_adaptive.experiments.campaigns` runs Monte-Carlo campaigns over
drawn robots, measurement noise and actuator faults, on any executor, and
summarises them in a CSV file, a report and figures.
"""
