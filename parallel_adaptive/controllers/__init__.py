"""Controllers: the paper's adaptive backstepping, its contrast, and baselines.

:mod:`~parallel_adaptive.controllers.base` holds the interface (:class:`Controller`,
:class:`ControlOutput`) and what the adaptive laws share (:class:`Projection`, the
checks of gains and references); :mod:`~parallel_adaptive.controllers.adaptive` the
adaptive laws on a :class:`~parallel_adaptive.LinearParametrization`;
:mod:`~parallel_adaptive.controllers.gains` the scale-free gains of the backstepping law and
the check of its sampled loop; :mod:`~parallel_adaptive.controllers.model_based` the fixed-model baselines;
:mod:`~parallel_adaptive.controllers.faults` the actuator faults that wrap any
controller; :mod:`~parallel_adaptive.controllers.measurement` the task velocity a
controller measures (exact, or filtered from the measured x);
:mod:`~parallel_adaptive.controllers.registry` the table of controllers known by name.
"""

from .adaptive import AdaptiveBackstepping, AdaptiveJacobian
from .base import Controller, ControlOutput, Projection
from .gains import Gains
from .measurement import FilteredTaskVelocity
from .model_based import ComputedTorque, PDGravity
from .registry import CONTROLLERS, ControllerKind, controller_kind

__all__ = [
    "CONTROLLERS",
    "AdaptiveBackstepping",
    "AdaptiveJacobian",
    "ComputedTorque",
    "ControlOutput",
    "ControllerKind",
    "Gains",
    "Controller",
    "FilteredTaskVelocity",
    "PDGravity",
    "Projection",
    "controller_kind",
]
