"""Controllers: the paper's adaptive backstepping, its contrast, and baselines.

:mod:`~parallel_adaptive.controllers.interface` holds the interface (:class:`Controller`,
:class:`ControlOutput`), :mod:`~parallel_adaptive.controllers.checks` the checks of
gains, references and controller objects, and :mod:`~parallel_adaptive.controllers.base`
what the task-space laws share (:class:`Projection`, the inverse of an estimated task
Jacobian); :mod:`~parallel_adaptive.controllers.adaptive` the adaptive laws on a
:class:`~parallel_adaptive.LinearParametrization`;
:mod:`~parallel_adaptive.controllers.gains` the scale-free gains of the backstepping law and
the check of its sampled loop; :mod:`~parallel_adaptive.controllers.model_based` the fixed-model baselines;
:mod:`~parallel_adaptive.controllers.faults` the actuator faults that wrap any
controller; :mod:`~parallel_adaptive.controllers.measurement` the task velocity a
controller measures (exact, or filtered from the measured x);
:mod:`~parallel_adaptive.controllers.registry` the table of controllers known by name.
"""

from .adaptive import AdaptiveBackstepping, AdaptiveJacobian
from .base import Projection
from .gains import Gains
from .interface import Controller, ControlOutput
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
