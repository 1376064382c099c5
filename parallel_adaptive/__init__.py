"""parallel_adaptive: closed-chain robots from URDF, their kinematics, dynamics and adaptive control.

Built on Pinocchio. The subpackages follow the data flow: ``description`` (the
sidecar and its URDFs), ``model`` (the closed-loop model and its data),
``kinematics`` (:class:`ParallelRobot`, :func:`load_robot`), ``dynamics``,
``identification`` (:class:`LinearParametrization`), ``controllers``,
``simulation`` (:func:`simulate`, :class:`SimulationResult`), ``analysis``
(metrics, figures), ``experiments`` (the paper's comparison, :func:`run_campaign`)
and ``viewer`` (:class:`Viewer`), on top of the foundation modules (the error
family, argument checks, atomic output files, reference trajectories). This
module gathers the public names of all of them; see docs/architecture.md.
"""

from .analysis.metrics import Metrics, compute_metrics
from .controllers import AdaptiveBackstepping, AdaptiveJacobian, ComputedTorque, Gains, PDGravity
from .exceptions import (
    ConvergenceError,
    DescriptionError,
    InvalidInputError,
    MobilityError,
    NameNotFoundError,
    ParallelAdaptiveError,
    ParametrizationError,
    SamplingWarning,
    SingularityError,
    UnreachableTargetError,
    ViewerError,
)
from .experiments.campaigns import run_campaign
from .files import OutputError
from .identification.parametrization import LinearParametrization
from .kinematics.robot import ParallelRobot, load_robot
from .references import Circle, PoseCircle, ReferenceSample, SetPoint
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
    "Gains",
    "InvalidInputError",
    "LinearParametrization",
    "Metrics",
    "MobilityError",
    "NameNotFoundError",
    "OutputError",
    "PDGravity",
    "PoseCircle",
    "ParallelAdaptiveError",
    "ParallelRobot",
    "ParametrizationError",
    "ReferenceSample",
    "ResultFileError",
    "SamplingWarning",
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
