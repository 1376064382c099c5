"""Simulation: a robot under a controller, integrated and recorded.

The layer after the controllers:

- ``plant``: the true mechanism, its :class:`Measurement` and its RK4 steps
  (:class:`ClosedLoopPlant`, :class:`TreeDynamics`);
- ``simulate``: :func:`simulate`, a closed-loop run;
- ``results``: :class:`SimulationResult`, saved as ``.npz`` and read back by :func:`load_result`;
- ``result_format``: the layout of a result file, checked when it is read.
"""

from .plant import ClosedLoopPlant, Measurement, TreeDynamics
from .result_format import ResultFileError
from .results import SimulationResult, load_result
from .simulate import simulate

__all__ = [
    "ClosedLoopPlant",
    "Measurement",
    "ResultFileError",
    "SimulationResult",
    "TreeDynamics",
    "load_result",
    "simulate",
]
