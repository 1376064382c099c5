"""parallel_adaptive: closed-chain robots from URDF, their kinematics, dynamics and
adaptive control, built on Pinocchio."""

from .exceptions import (
    ConvergenceError,
    DescriptionError,
    InvalidInputError,
    MobilityError,
    NameNotFoundError,
    ParallelAdaptiveError,
    ParametrizationError,
    SingularityError,
    UnreachableTargetError,
)
from .robot import ParallelRobot, load_robot

__version__ = "0.1.0"

__all__ = [
    "ConvergenceError",
    "DescriptionError",
    "InvalidInputError",
    "MobilityError",
    "NameNotFoundError",
    "ParallelAdaptiveError",
    "ParallelRobot",
    "ParametrizationError",
    "SingularityError",
    "UnreachableTargetError",
    "__version__",
    "load_robot",
]
