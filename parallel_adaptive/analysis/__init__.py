"""What a recorded run says: metrics, the paper's Lyapunov function, and figures.

See :mod:`~parallel_adaptive.analysis.metrics` and :mod:`~parallel_adaptive.analysis.plotting`.
"""
