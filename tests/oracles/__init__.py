"""Straightforward implementations of what the package computes on its fast paths.

Each oracle follows the textbook formula with separate Pinocchio calls and dense
linear algebra (an SVD pseudo-inverse), independent of the package's
:mod:`parallel_adaptive.model.closed_loop` and of the batched lifting. The tests compare
the package against them; benchmarks time both.
"""
