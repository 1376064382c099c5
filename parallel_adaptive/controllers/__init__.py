"""Controllers: the paper's adaptive backstepping, its contrast, and baselines."""

from .adaptive import AdaptiveBackstepping, AdaptiveJacobian
from .base import Controller, ControlOutput, Projection
from .model_based import ComputedTorque, PDGravity

__all__ = [
    "AdaptiveBackstepping",
    "AdaptiveJacobian",
    "ComputedTorque",
    "ControlOutput",
    "Controller",
    "PDGravity",
    "Projection",
]
