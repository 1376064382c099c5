"""Along a run: the margin of the parallel singularity, its near-singular passages, the error's decay rate."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot
    from ..simulation.results import SimulationResult

#: σ_min(A_p) below which the motion counts as near the parallel singularity.
NEAR_SINGULAR = 0.05
#: Samples between two evaluations of σ_min(A_p) (5 ms at the 1 ms plant step).
MARGIN_STRIDE = 5
#: Window of the fit of the error's exponential decay, as fractions of the run.
DECAY_WINDOW = (0.25, 0.75)


def singularity_margin(result: SimulationResult, robot: ParallelRobot,
                       stride: int = MARGIN_STRIDE) -> tuple[np.ndarray, np.ndarray]:
    """``(t, σ_min(A_p))`` along a run, every ``stride`` samples, with the robot's (true) lengths."""
    index = np.arange(0, len(result.t), stride)
    return result.t[index], np.array([robot.singularity_margins(result.q[i]).parallel for i in index])


def passages(t: np.ndarray, margin: np.ndarray, threshold: float = NEAR_SINGULAR) -> list[tuple[float, float]]:
    """The intervals ``(start, end)`` [s] of the samples where ``margin`` is below ``threshold``."""
    below = np.asarray(margin) < threshold
    intervals, start = [], None
    for k, flag in enumerate(below):
        if flag and start is None:
            start = t[k]
        if not flag and start is not None:
            intervals.append((float(start), float(t[k - 1])))
            start = None
    if start is not None:
        intervals.append((float(start), float(t[-1])))
    return intervals


def decay_rate(t: np.ndarray, values: np.ndarray, window: tuple[float, float] = DECAY_WINDOW) -> float:
    """Slope of the least-squares line through ``−log(values)`` over a window of the run [1/s]; NaN without data.

    Args:
        t: Sample times [s].
        values: A positive signal, e.g. |e|.
        window: The part of the run fitted, as fractions of its length.
    """
    span = t[-1] - t[0]
    keep = (t >= t[0] + window[0] * span) & (t <= t[0] + window[1] * span) & (values > 0)
    if keep.sum() < 2:
        return math.nan
    return float(-np.polyfit(t[keep], np.log(values[keep]), 1)[0])
