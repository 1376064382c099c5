"""What a campaign is: the robot, the scenario, the controllers and what each run draws.

A :class:`CampaignSpec` holds the campaign's controllers (:class:`ControllerSpec`,
written ``NAME[:option=value,...]``, e.g. ``backstepping:projection=0.5``; the option
``velocity_filter=0.005`` gives any controller ẋ filtered from the measured x) and what
each run draws (:mod:`~parallel_adaptive.experiments.campaigns.draws`: perturbation,
noise, fault, torque limit, with their text syntax); :func:`make_spec` checks it all
against the robot. The specs print back in the canonical text form stored in
``campaign.json``. The names of ``draws`` and ``syntax`` can be imported from here too.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...controllers.registry import CONTROLLERS, controller_kind
from .draws import NOISE_SIGNALS, FaultSpec, Perturbation, Range, format_noise, parse_noise, parse_torque_limit
from .errors import CampaignSpecError
from .syntax import SYNTAX, format_number, parse_number, parse_pairs

if TYPE_CHECKING:
    from ...kinematics.robot import ParallelRobot

__all__ = [
    "NOISE_SIGNALS",
    "SYNTAX",
    "CampaignSpec",
    "ControllerSpec",
    "FaultSpec",
    "Perturbation",
    "Range",
    "format_noise",
    "format_number",
    "MEASUREMENT_OPTIONS",
    "make_spec",
    "parse_noise",
    "parse_torque_limit",
]

#: Controller options of every controller that set what it measures: ``velocity_filter=T`` gives it ẋ
#: from the measured x through the filter of time constant T [s]
#: (:class:`~parallel_adaptive.controllers.measurement.FilteredTaskVelocity`).
MEASUREMENT_OPTIONS = ("velocity_filter",)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller kind and the options (keyword arguments of its class) it is built with."""

    kind: str
    options: tuple[tuple[str, float], ...] = ()

    @classmethod
    def parse(cls, value: str | ControllerSpec) -> ControllerSpec:
        """A controller from its label ``NAME[:option=value,...]``; a :class:`ControllerSpec` as it is.

        Args:
            value: The label, e.g. ``"backstepping:projection=0.5"``.

        Raises:
            CampaignSpecError: Not text, an unknown controller, an option its class
                does not take, or a value that is not a positive number.
        """
        if isinstance(value, ControllerSpec):
            return value
        syntax = f"{SYNTAX['controller']}; NAME is one of: {', '.join(CONTROLLERS)}"
        if not isinstance(value, str) or not value.strip():
            raise CampaignSpecError("controller", value, "expected NAME[:option=value,...]", syntax)
        kind, _, rest = value.strip().partition(":")
        if kind not in CONTROLLERS:
            raise CampaignSpecError("controller", value, f"unknown controller '{kind}'", syntax)
        allowed = controller_kind(kind).options + MEASUREMENT_OPTIONS
        options = []
        for key, text in parse_pairs("controller", rest) if rest else []:
            if key not in allowed:
                raise CampaignSpecError("controller", value, f"{kind} has no option '{key}'; its options are: "
                                        f"{', '.join(allowed)}", syntax)
            options.append((key, parse_number("controller", value, key, text, strict=True)))
        return cls(kind, tuple(options))

    @property
    def label(self) -> str:
        """The name used in the CSV, the report and the figures (the canonical text)."""
        options = ",".join(f"{k}={format_number(v)}" for k, v in self.options)
        return f"{self.kind}:{options}" if options else self.kind

    def __str__(self) -> str:
        return self.label


@dataclass(frozen=True)
class CampaignSpec:
    """Everything that fixes a campaign's runs; picklable, and sent to the workers.

    Attributes:
        robot: Robot name in robots/ or sidecar path (resolved again by each worker).
        scenario: Scenario of the sidecar (reference, start, uncertainty model).
        controllers: The controller configurations; every one runs on every draw.
        runs: Number of draws (run ids 0 … runs − 1).
        seed: Campaign seed; run ``i`` draws from ``SeedSequence(seed, spawn_key=(i,))``.
        perturb: Widths of the drawn lengths and masses, around the ``around`` set.
        noise: ``((signal, sigma), ...)`` of the measurement noise.
        fault: Actuator fault, or None.
        torque_limit: Torque saturation [N·m or N], or None.
        duration: Simulated time of each run [s].
        around: Parameter set the draws are centred on (the scenario's nominal one by default).
        dt: Plant step [s].
        tolerance: A run succeeds when it completes with final |e| below this [m].
    """

    robot: str
    scenario: str
    controllers: tuple[ControllerSpec, ...]
    runs: int
    seed: int = 0
    perturb: Perturbation = Perturbation()
    noise: tuple[tuple[str, float], ...] = ()
    fault: FaultSpec | None = None
    torque_limit: Range | None = None
    duration: float = 20.0
    around: str = "nominal"
    dt: float = 1e-3
    tolerance: float = 1e-3

    @property
    def labels(self) -> list[str]:
        """Controller labels, in the campaign's order."""
        return [c.label for c in self.controllers]

    def controller(self, label: str) -> ControllerSpec:
        """The controller with this label.

        Args:
            label: A label of :attr:`labels`.

        Raises:
            CampaignSpecError: The campaign has no such controller.
        """
        for item in self.controllers:
            if item.label == label:
                return item
        raise CampaignSpecError("controller", label, f"not in this campaign ({', '.join(self.labels)})")

    def to_dict(self) -> dict[str, Any]:
        """Plain values (specs in their text form), as written to ``campaign.json``."""
        return {
            "robot": self.robot, "scenario": self.scenario, "controllers": self.labels, "runs": self.runs,
            "seed": self.seed, "perturb": str(self.perturb), "noise": format_noise(self.noise),
            "fault": str(self.fault) if self.fault else "none",
            "torque_limit": str(self.torque_limit) if self.torque_limit else "none",
            "duration": self.duration, "around": self.around, "dt": self.dt, "tolerance": self.tolerance,
        }

    def identity(self) -> dict[str, Any]:
        """What two campaigns must share to write into one folder: all but the number of runs."""
        values = self.to_dict()
        del values["runs"]
        return values

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> CampaignSpec:
        """The spec written by :meth:`to_dict` (not checked against the robot).

        Args:
            values: What :meth:`to_dict` returned (``campaign.json``'s ``spec``).

        Raises:
            CampaignSpecError: A key is missing or a value malformed.
        """
        try:
            return cls(
                robot=values["robot"], scenario=values["scenario"],
                controllers=tuple(ControllerSpec.parse(c) for c in values["controllers"]),
                runs=int(values["runs"]), seed=int(values["seed"]), perturb=Perturbation.parse(values["perturb"]),
                noise=parse_noise(values["noise"]), fault=FaultSpec.parse(values["fault"]),
                torque_limit=parse_torque_limit(values["torque_limit"]), duration=float(values["duration"]),
                around=values["around"], dt=float(values["dt"]), tolerance=float(values["tolerance"]),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise CampaignSpecError("campaign", dict(values), f"not a campaign spec ({error!r})") from error


def _count(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise CampaignSpecError(name, value, f"must be an integer >= {minimum}")
    return value


def make_spec(robot: str | Path | ParallelRobot, runs: int,
              controllers: str | ControllerSpec | Iterable[str | ControllerSpec] = ("backstepping",),
              scenario: str | None = None, perturb: str | Mapping[str, float] | Perturbation | None = None,
              noise: str | Mapping[str, float] | None = None, fault: str | Mapping[str, Any] | FaultSpec | None = None,
              torque_limit: float | str | tuple[float, float] | Range | None = None, duration: float | None = None,
              seed: int = 0, around: str | None = None, dt: float = 1e-3, tolerance: float = 1e-3) -> CampaignSpec:
    """A checked :class:`CampaignSpec`; see :func:`~parallel_adaptive.run_campaign` for the arguments.

    The robot is loaded once here, so that unknown names fail before any run starts.

    Raises:
        CampaignSpecError: A malformed argument or spec, or a name the robot does not have.
        DescriptionError, NameNotFoundError: The robot or the scenario cannot be loaded.
    """
    from ...description.scenarios import load_scenario
    from ...kinematics.robot import ParallelRobot, load_robot

    if isinstance(robot, ParallelRobot):
        robot = str(robot.description.path)
    if not isinstance(robot, str | Path):
        raise CampaignSpecError("robot", robot, "give a robot name in robots/ or a sidecar path")
    robot = str(robot)
    runs = _count("runs", runs, 1)
    seed = _count("seed", seed, 0)
    if isinstance(controllers, str | ControllerSpec):
        controllers = [controllers]
    controllers = tuple(ControllerSpec.parse(c) for c in controllers)
    labels = [c.label for c in controllers]
    if not controllers or len(set(labels)) != len(labels):
        raise CampaignSpecError("controller", labels, "give one or more distinct controllers", SYNTAX["controller"])
    for name, value in (("dt", dt), ("tolerance", tolerance)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0 or math.isinf(value):
            raise CampaignSpecError(name, value, "must be a positive number")
    base = load_robot(robot, parameters=None)
    chosen = load_scenario(base, scenario)
    around = around or chosen.adaptation.nominal
    base = load_robot(robot, parameters=around)
    if duration is None:
        duration = chosen.duration
    if isinstance(duration, bool) or not isinstance(duration, int | float) or not 0 < duration < math.inf:
        raise CampaignSpecError("duration", duration, "must be a positive number of seconds")
    spec = CampaignSpec(
        robot=robot, scenario=chosen.name, controllers=controllers, runs=runs, seed=seed,
        perturb=Perturbation.parse(perturb), noise=parse_noise(noise), fault=FaultSpec.parse(fault),
        torque_limit=parse_torque_limit(torque_limit), duration=float(duration), around=around, dt=float(dt),
        tolerance=float(tolerance),
    )
    spec.perturb.check(base)
    if spec.fault is not None:
        spec.fault.check(base)
    return spec
