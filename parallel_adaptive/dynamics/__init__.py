"""Closed-loop dynamics in active coordinates and the exact Slotine–Li regressors.

:mod:`~parallel_adaptive.dynamics.reduced` gives ``M1``, ``C1``, ``G1`` and forward
and inverse dynamics; :mod:`~parallel_adaptive.dynamics.regressors` the regressors
``Y_SL`` of the tree and ``Y1`` of the mechanism.
"""
