"""Simulation: a robot under a controller, integrated and recorded.

The layer after the controllers, in the order a run uses its modules:

- ``checks``: the checks of ``simulate``'s arguments, into one :class:`RunSettings`;
- ``plant``: the true mechanism, its :class:`Measurement` and its RK4 steps
  (:class:`ClosedLoopPlant`, :class:`TreeDynamics`);
- ``stepper``: the loop's body, the control law with a zero-order hold and one plant step;
- ``recorder``: the samples, in memory or streamed to disk, and the final result;
- ``loop``: :func:`simulate`, which runs the four;
- ``results``: :class:`SimulationResult`, saved as ``.npz`` and read back by :func:`load_result`;
- ``result_format``: the layout of a result file, checked when it is read.
"""

from .checks import RunSettings
from .loop import simulate
from .plant import ClosedLoopPlant, Measurement, TreeDynamics
from .result_format import ResultFileError
from .results import SimulationResult, load_result

__all__ = [
    "ClosedLoopPlant",
    "Measurement",
    "ResultFileError",
    "RunSettings",
    "SimulationResult",
    "TreeDynamics",
    "load_result",
    "simulate",
]
