"""Controllers: the paper's adaptive backstepping, its contrast, and baselines."""

from .adaptive import AdaptiveBackstepping, AdaptiveJacobian
from .base import Controller, ControlOutput, Projection
from .model_based import ComputedTorque, PDGravity
from .registry import CONTROLLERS, ControllerKind, controller_kind

__all__ = [
    "CONTROLLERS",
    "AdaptiveBackstepping",
    "AdaptiveJacobian",
    "ComputedTorque",
    "ControlOutput",
    "ControllerKind",
    "Controller",
    "PDGravity",
    "Projection",
    "controller_kind",
]
