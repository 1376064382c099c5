"""What a recorded run says: metrics, the paper's Lyapunov function, and figures.

See :mod:`~parallel_adaptive.analysis.metrics` (its quantities sample by sample in
:mod:`~parallel_adaptive.analysis.series`, ``V`` in :mod:`~parallel_adaptive.analysis.lyapunov`)
and :mod:`~parallel_adaptive.analysis.plotting`.
"""
