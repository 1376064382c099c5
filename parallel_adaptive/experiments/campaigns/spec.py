"""What a campaign is: the robot, the scenario, the controllers and what each run draws.

Specs have a short text syntax (the command line's) and plain-value forms (dicts)
for the Python API; both give the same frozen dataclasses, which print back in the
canonical text form stored in ``campaign.json``:

* perturbation ``lengths=0.05,masses=0.1``: relative half-widths of uniform draws,
  every length ``ℓ = ℓ_nominal (1 + w u)`` and link mass likewise, ``u ~ U(−1, 1)``;
  a length or link name sets its own width (``l0=0`` keeps ``l0`` nominal).
  ``start=0.05`` shifts the scenario's start: every active coordinate by ``w u``
  (an absolute half-width, rad or m), the configuration then assembled from them.
* noise ``q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4``: standard deviations of the white
  measurement noise (``simulate``'s ``sensor_noise``).
* fault ``t=5,gain=0.5,joint=A``: from ``t`` [s] on, actuator ``A`` delivers
  ``gain`` times its command (several joints ``joint=A+E``; all without ``joint``).
  ``t`` and ``gain`` may be ranges ``LOW..HIGH``, drawn per run.
* torque limit ``2.0`` or ``1.5..3`` [N·m or N]: symmetric saturation, fixed or drawn.
* controller ``NAME[:option=value,...]``: ``backstepping:projection=0.5``;
  ``velocity_filter=0.005`` gives any controller ẋ filtered from the measured x.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...controllers.registry import CONTROLLERS, controller_kind
from .errors import CampaignSpecError

if TYPE_CHECKING:
    import numpy as np

    from ...kinematics.robot import ParallelRobot

SYNTAX = {
    "perturb": "lengths=0.05,masses=0.1 (relative half-widths in [0, 1); a length or link name sets its own, "
               "e.g. l0=0; start=0.05 shifts each active start coordinate by up to 0.05 rad or m)",
    "noise": "q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4 (standard deviations >= 0 of some of q, v, x, x_dot)",
    "fault": "t=5,gain=0.5[,joint=A[+E]] (t [s] >= 0 and gain >= 0, each a number or a range LOW..HIGH)",
    "torque_limit": "2.0 or LOW..HIGH (a positive number, N·m for a revolute actuator and N for a prismatic one, "
                    "or a range drawn per run)",
    "controller": "NAME[:option=value,...], e.g. backstepping:projection=0.5",
}
NOISE_SIGNALS = ("q", "v", "x", "x_dot")
#: Controller options of every controller that set what it measures: ``velocity_filter=T`` gives it ẋ
#: from the measured x through the filter of time constant T [s]
#: (:class:`~parallel_adaptive.controllers.measurement.FilteredTaskVelocity`).
MEASUREMENT_OPTIONS = ("velocity_filter",)
#: Controller options that are not numbers a campaign can set.

def format_number(value: float) -> str:
    """Shortest text that reads back as the same float (``0.05``, ``1e-05``)."""
    short = format(value, "g")
    return short if float(short) == value else repr(float(value))


def _pairs(option: str, text: str) -> list[tuple[str, str]]:
    """``key=value`` items of a comma-separated spec; [] for '' or 'none'."""
    if not isinstance(text, str):
        raise CampaignSpecError(option, text, "expected text", SYNTAX[option])
    text = text.strip()
    if text.lower() in ("", "none"):
        return []
    items, seen = [], set()
    for part in text.split(","):
        key, sep, value = (s.strip() for s in part.partition("="))
        if not sep or not key or not value:
            raise CampaignSpecError(option, text, f"'{part.strip()}' is not key=value", SYNTAX[option])
        if key in seen:
            raise CampaignSpecError(option, text, f"'{key}' is given twice", SYNTAX[option])
        seen.add(key)
        items.append((key, value))
    return items


def _number(option: str, text: object, key: str, value: object, low: float = 0.0, high: float = math.inf,
            strict: bool = False) -> float:
    """A finite number in [low, high) (or (low, high) when strict)."""
    try:
        number = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        number = math.nan
    bad = not math.isfinite(number) or number < low or (strict and number == low) or number >= high
    if bad:
        bounds = f"{'>' if strict else '>='} {format_number(low)}" + (f" and < {format_number(high)}"
                                                                       if math.isfinite(high) else "")
        raise CampaignSpecError(option, text, f"{key} must be a number {bounds}, got {value!r}", SYNTAX[option])
    return number


@dataclass(frozen=True)
class Range:
    """A value, or a uniform range drawn per run (``low == high`` for a fixed value)."""

    low: float
    high: float

    @classmethod
    def parse(cls, option: str, text: object, key: str, value: object, strict: bool = False) -> Range:
        """A range from ``"LOW..HIGH"``, a pair ``(low, high)`` or a single number (fixed).

        Bounds are finite and >= 0 (> 0 with ``strict``), and LOW <= HIGH.

        Args:
            option: The spec the value belongs to (``"fault"``, ``"torque_limit"``), for the message.
            text: The whole spec as given, for the message.
            key: The item's name in the spec (``"t"``, ``"gain"``), for the message.
            value: The item's value.
            strict: Refuse zero.

        Raises:
            CampaignSpecError: Not a number or a range, a bound out of bounds, or LOW > HIGH.
        """
        if isinstance(value, str) and ".." in value:
            low_text, _, high_text = value.partition("..")
            low = _number(option, text, key, low_text, strict=strict)
            high = _number(option, text, key, high_text, strict=strict)
            if low > high:
                raise CampaignSpecError(option, text, f"the range of {key} has LOW > HIGH", SYNTAX[option])
            return cls(low, high)
        if isinstance(value, list | tuple) and len(value) == 2:
            return cls.parse(option, text, key, f"{value[0]}..{value[1]}", strict)
        number = _number(option, text, key, value, strict=strict)
        return cls(number, number)

    def draw(self, rng: np.random.Generator) -> float:
        """One value; consumes one uniform number even when fixed, so other draws do not shift.

        Args:
            rng: The run's stream for this kind of draw.
        """
        return self.low + (self.high - self.low) * rng.uniform()

    def __str__(self) -> str:
        low = format_number(self.low)
        return low if self.low == self.high else f"{low}..{format_number(self.high)}"


@dataclass(frozen=True)
class Perturbation:
    """Relative half-widths of the uniform draws of lengths and link masses, and the start's.

    Attributes:
        lengths: Width of every length.
        masses: Width of every link mass.
        named: ``((name, width), ...)`` for single lengths or links, overriding those.
        start: Half-width of the shift of each active start coordinate [rad or m], absolute.
    """

    lengths: float = 0.0
    masses: float = 0.0
    named: tuple[tuple[str, float], ...] = ()
    start: float = 0.0

    @classmethod
    def parse(cls, value: str | Mapping[str, float] | Perturbation | None) -> Perturbation:
        """A perturbation from its text (``"lengths=0.05,masses=0.1,l0=0"``) or a dict.

        Widths are in [0, 1); None gives no perturbation, a :class:`Perturbation`
        is returned as it is. Names other than ``lengths`` and ``masses`` are checked
        against the robot later (:meth:`check`).

        Args:
            value: The spec.

        Raises:
            CampaignSpecError: Not ``key=width`` items, a key given twice, or a width
                out of [0, 1).
        """
        if value is None or isinstance(value, Perturbation):
            return value or cls()
        items = list(value.items()) if isinstance(value, Mapping) else _pairs("perturb", value)
        widths = {key: _number("perturb", value, key, width, high=1.0) for key, width in items}
        return cls(widths.pop("lengths", 0.0), widths.pop("masses", 0.0), start=widths.pop("start", 0.0),
                   named=tuple(widths.items()))

    def width(self, name: str, kind: str) -> float:
        """Width of one length (kind ``"length"``) or link mass (``"mass"``)."""
        named = dict(self.named)
        return named.get(name, self.lengths if kind == "length" else self.masses)

    def check(self, robot: ParallelRobot) -> None:
        """Every named item is a length or a link with a mass of the robot.

        Args:
            robot: The campaign's robot.

        Raises:
            CampaignSpecError: A name is neither (the message lists the robot's).
        """
        known = list(robot.parameters) + list(robot.masses)
        for name, _ in self.named:
            if name not in known:
                raise CampaignSpecError(
                    "perturb", str(self), f"'{name}' is neither 'lengths', 'masses', a length nor a link of "
                    f"{robot.name}; lengths: {', '.join(robot.parameters)}; links: {', '.join(robot.masses)}",
                    SYNTAX["perturb"],
                )

    def __str__(self) -> str:
        items = [("lengths", self.lengths), ("masses", self.masses), ("start", self.start), *self.named]
        return ",".join(f"{k}={format_number(w)}" for k, w in items
                        if w or k not in ("lengths", "masses", "start")) or "none"


def parse_noise(value: str | Mapping[str, float] | None) -> tuple[tuple[str, float], ...]:
    """Standard deviations by signal, in the order q, v, x, x_dot (zeros left out).

    Args:
        value: ``"q=1e-4,v=1e-3"``, a dict of the same, or None for no noise.

    Returns:
        ``((signal, sigma), ...)``, as ``simulate``'s ``sensor_noise`` items.

    Raises:
        CampaignSpecError: An unknown signal, or a sigma that is not a finite number >= 0.
    """
    if value is None:
        return ()
    items = list(value.items()) if isinstance(value, Mapping) else _pairs("noise", value)
    sigmas = {}
    for key, sigma in items:
        if key not in NOISE_SIGNALS:
            raise CampaignSpecError("noise", value, f"unknown signal '{key}'", SYNTAX["noise"])
        sigmas[key] = _number("noise", value, key, sigma)
    return tuple((key, sigmas[key]) for key in NOISE_SIGNALS if sigmas.get(key))


def format_noise(noise: Iterable[tuple[str, float]]) -> str:
    """The text form of :func:`parse_noise`'s items (``"q=0.0001,v=0.001"``), ``"none"`` for none.

    Args:
        noise: ``((signal, sigma), ...)``.
    """
    return ",".join(f"{key}={format_number(sigma)}" for key, sigma in noise) or "none"


@dataclass(frozen=True)
class FaultSpec:
    """A drop of actuator torque gain at a time, both possibly drawn per run.

    Attributes:
        time: Fault time [s].
        gain: Torque gain after the fault.
        joints: Active joints that lose torque; every actuator if empty.
    """

    time: Range
    gain: Range
    joints: tuple[str, ...] = ()

    @classmethod
    def parse(cls, value: str | Mapping[str, Any] | FaultSpec | None) -> FaultSpec | None:
        """A fault from its text (``"t=5,gain=0.5,joint=A+E"``) or a dict.

        ``t`` (or ``time``) and ``gain`` are numbers >= 0 or ranges ``LOW..HIGH``;
        ``joint`` (or ``joints``) is ``A+E`` or a sequence of names, every actuator
        when left out. A :class:`FaultSpec` is returned as it is. Joint names are
        checked against the robot later (:meth:`check`).

        Args:
            value: The spec; None, ``""`` or ``"none"`` for no fault.

        Returns:
            The fault, or None without one.

        Raises:
            CampaignSpecError: An unknown key, ``t`` or ``gain`` missing, or a
                malformed number or range.
        """
        if value is None or isinstance(value, FaultSpec):
            return value
        items = dict(value.items() if isinstance(value, Mapping) else _pairs("fault", value))
        if not items:
            return None
        unknown = set(items) - {"t", "time", "gain", "joint", "joints"}
        if unknown:
            raise CampaignSpecError("fault", value, f"unknown key(s) {sorted(unknown)}", SYNTAX["fault"])
        time = items.get("t", items.get("time"))
        if time is None or "gain" not in items:
            raise CampaignSpecError("fault", value, "give both t and gain", SYNTAX["fault"])
        joints = items.get("joint", items.get("joints", ()))
        if isinstance(joints, str):
            joints = tuple(j.strip() for j in joints.split("+") if j.strip())
        return cls(Range.parse("fault", value, "t", time), Range.parse("fault", value, "gain", items["gain"]),
                   tuple(joints))

    def check(self, robot: ParallelRobot) -> None:
        """Every named joint is an active joint of the robot.

        Args:
            robot: The campaign's robot.

        Raises:
            CampaignSpecError: A joint is not (the message lists the actuated joints).
        """
        for joint in self.joints:
            if joint not in robot.actuated_joints:
                raise CampaignSpecError(
                    "fault", str(self), f"'{joint}' is not an actuated joint of {robot.name}; actuated joints are: "
                    f"{', '.join(robot.actuated_joints)}", SYNTAX["fault"],
                )

    def __str__(self) -> str:
        joint = f",joint={'+'.join(self.joints)}" if self.joints else ""
        return f"t={self.time},gain={self.gain}{joint}"


def parse_torque_limit(value: float | str | tuple[float, float] | Range | None) -> Range | None:
    """A torque limit [N·m or N]: a positive number, or a range ``"LOW..HIGH"`` (or a pair) drawn per run.

    Args:
        value: The limit; None, ``""`` or ``"none"`` for none. A :class:`Range` is
            returned as it is.

    Returns:
        The limit as a range (``low == high`` when fixed), or None.

    Raises:
        CampaignSpecError: Not a positive number or range.
    """
    if value is None or isinstance(value, Range):
        return value
    if isinstance(value, str) and value.strip().lower() in ("", "none"):
        return None
    return Range.parse("torque_limit", value, "the limit", value.strip() if isinstance(value, str) else value,
                       strict=True)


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
        for key, text in _pairs("controller", rest) if rest else []:
            if key not in allowed:
                raise CampaignSpecError("controller", value, f"{kind} has no option '{key}'; its options are: "
                                        f"{', '.join(allowed)}", syntax)
            options.append((key, _number("controller", value, key, text, strict=True)))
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
