"""Experiments: the paper's comparison (its Section 4), the gain search, the claims, robustness campaigns.

:mod:`~parallel_adaptive.experiments.paper` holds what the paper fixes (the robot,
the scenarios, its 14-entry θ1, the tuned gains); :mod:`~parallel_adaptive.experiments.variants`
the controller configurations that :mod:`~parallel_adaptive.experiments.reproduce`
runs on the paper's scenarios, writing the runs, the figures, the metrics tables
(:mod:`~parallel_adaptive.experiments.metrics_table`) and the numbers of
:mod:`~parallel_adaptive.experiments.details`, from which
:mod:`~parallel_adaptive.experiments.results_doc` writes docs/results.md;
:mod:`~parallel_adaptive.experiments.tuning` tunes any controller by one pattern
search and :mod:`~parallel_adaptive.experiments.claims` tests the paper's claims on
paired draws, both through :mod:`~parallel_adaptive.experiments.campaigns`, which
runs Monte-Carlo campaigns over drawn robots, starts, measurement noise and actuator
faults, on any executor, and summarises them in a CSV file, a report and figures.
"""
