"""parallel_adaptive: closed-chain robots from URDF, their kinematics, dynamics and
adaptive control, built on Pinocchio."""

from .analysis.metrics import Metrics, compute_metrics
from .controllers import AdaptiveBackstepping, AdaptiveJacobian, ComputedTorque, PDGravity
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
    ViewerError,
)
from .experiments.campaigns import run_campaign
from .files import OutputError
from .identification.parametrization import LinearParametrization
from .kinematics.robot import ParallelRobot, load_robot
from .references import Circle, ReferenceSample, SetPoint
from .simulation import simulate
from .simulation.result_format import ResultFileError
from .simulation.results import SimulationResult, load_result
from .viewer.viewer import Viewer

__version__ = "0.1.0"

__all__ = [
    "AdaptiveBackstepping",
    "AdaptiveJacobian",
    "Circle",
    "ComputedTorque",
    "ConvergenceError",
    "DescriptionError",
    "InvalidInputError",
    "LinearParametrization",
    "Metrics",
    "MobilityError",
    "NameNotFoundError",
    "OutputError",
    "PDGravity",
    "ParallelAdaptiveError",
    "ParallelRobot",
    "ParametrizationError",
    "ReferenceSample",
    "ResultFileError",
    "SetPoint",
    "SimulationResult",
    "SingularityError",
    "UnreachableTargetError",
    "Viewer",
    "ViewerError",
    "compute_metrics",
    "__version__",
    "load_result",
    "load_robot",
    "run_campaign",
    "simulate",
]
