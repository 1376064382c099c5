"""What each run of a campaign draws: lengths and masses, measurement noise, faults, torque limits.

Each has a short text syntax (the command line's) and a plain-value form (dicts)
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
  ``t`` and ``gain`` may be ranges ``LOW..HIGH`` (:class:`Range`), drawn per run.
* torque limit ``2.0`` or ``1.5..3`` [N·m or N]: symmetric saturation, fixed or drawn.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .errors import CampaignSpecError
from .syntax import SYNTAX, format_number, parse_number, parse_pairs

if TYPE_CHECKING:
    import numpy as np

    from ...kinematics.robot import ParallelRobot

#: The measured signals that noise may be added to, in their order.
NOISE_SIGNALS = ("q", "v", "x", "x_dot")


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
            low = parse_number(option, text, key, low_text, strict=strict)
            high = parse_number(option, text, key, high_text, strict=strict)
            if low > high:
                raise CampaignSpecError(option, text, f"the range of {key} has LOW > HIGH", SYNTAX[option])
            return cls(low, high)
        if isinstance(value, list | tuple) and len(value) == 2:
            return cls.parse(option, text, key, f"{value[0]}..{value[1]}", strict)
        number = parse_number(option, text, key, value, strict=strict)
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
        items = list(value.items()) if isinstance(value, Mapping) else parse_pairs("perturb", value)
        widths = {key: parse_number("perturb", value, key, width, high=1.0) for key, width in items}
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
    items = list(value.items()) if isinstance(value, Mapping) else parse_pairs("noise", value)
    sigmas = {}
    for key, sigma in items:
        if key not in NOISE_SIGNALS:
            raise CampaignSpecError("noise", value, f"unknown signal '{key}'", SYNTAX["noise"])
        sigmas[key] = parse_number("noise", value, key, sigma)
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
        items = dict(value.items() if isinstance(value, Mapping) else parse_pairs("fault", value))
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
