"""The controller configurations ``reproduce`` runs: the paper's comparison and its supplements.

A :class:`Variant` is a controller kind with its options (gains), the dynamic
parameters it adapts (the base parameters, or named lifted ones such as the paper's
14-entry θ1) and the measurement it gets (ẋ ideal or filtered from x, x with or
without noise). :func:`paper_variants` lists the ones of ``reproduce``, in groups:

* ``comparison``: backstepping at the paper's gains with the base parameters and
  with the paper's θ1, and the contrast (adaptive Jacobian, K_v = 0.5);
* ``measurement``: both laws with ẋ filtered from x, with noise on x, and both;
* ``kv``: the contrast with other K_v (K_v = 0 is the backstepping law);
* ``tuned``: both laws at the gains of the gain search (docs/results.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..controllers.measurement import DEFAULT_TIME_CONSTANT, MEASUREMENTS
from ..controllers.registry import PAPER_GAINS
from ..exceptions import InvalidInputError
from .paper import PAPER_THETA1_LIFTED, TUNED_GAINS

#: The groups of :func:`paper_variants`, in the order of the tables, and of the long runs.
GROUPS = ("comparison", "measurement", "kv", "tuned", "long")
#: K_v of the contrast's sweep (0.5, its default, is in the comparison).
KV_SWEEP = (0.0, 0.25, 1.0, 2.0, 4.0)
#: Standard deviation of the noise on x of the measurement group [m].
X_NOISE = 1e-5


@dataclass(frozen=True)
class Variant:
    """One controller configuration.

    Attributes:
        label: Its name in tables, file names and figure legends (no spaces).
        kind: The controller's name (``"backstepping"``, ``"adaptive-jacobian"``).
        options: Keyword arguments of the controller's class (gains), as ``(name, value)`` pairs.
        adapted: Lifted parameters adapted as θ1 (``LinearParametrization(adapted=...)``), or
            None for the base parameters.
        measurement: ``"ideal"`` (ẋ as the plant's) or ``"filtered"`` (ẋ from the measured x,
            :class:`~parallel_adaptive.controllers.measurement.FilteredTaskVelocity`).
        time_constant: The filter's time constant [s] (``"filtered"`` only).
        x_noise: Standard deviation of white noise on the measured x [m], 0 for none.
        group: Its group (:data:`GROUPS`).
    """

    label: str
    kind: str
    options: tuple[tuple[str, Any], ...] = ()
    adapted: tuple[str, ...] | None = None
    measurement: str = "ideal"
    time_constant: float = DEFAULT_TIME_CONSTANT
    x_noise: float = 0.0
    group: str = "comparison"

    def __post_init__(self) -> None:
        if self.measurement not in MEASUREMENTS:
            raise InvalidInputError(
                f"measurement {self.measurement!r} of variant {self.label!r} is not one of: {', '.join(MEASUREMENTS)}"
            )
        if not (math.isfinite(self.x_noise) and self.x_noise >= 0):
            raise InvalidInputError(f"x_noise of variant {self.label!r} must be a number >= 0, got {self.x_noise!r}")

    @property
    def measurement_text(self) -> str:
        """What the controller measures of the task, in words."""
        velocity = "ẋ ideal" if self.measurement == "ideal" else f"ẋ filtered (τ = {1e3 * self.time_constant:g} ms)"
        noise = f", x with noise σ = {1e6 * self.x_noise:g} µm" if self.x_noise else ""
        return velocity + noise


def paper_variants(measurement: str = "ideal", time_constant: float = DEFAULT_TIME_CONSTANT,
                   x_noise: float = 0.0) -> tuple[Variant, ...]:
    """The variants of ``reproduce`` (see the module).

    Args:
        measurement: The measurement of the comparison, K_v and tuned groups
            (``"ideal"`` or ``"filtered"``); the measurement group keeps its own.
        time_constant: The filter's time constant for those groups [s].
        x_noise: Noise on their measured x [m].

    Raises:
        InvalidInputError: An unknown measurement, or a negative noise.
    """
    shared = dict(measurement=measurement, time_constant=time_constant, x_noise=x_noise)
    paper = tuple(PAPER_GAINS.items())
    variants = [
        Variant("backstepping", "backstepping", paper, **shared),
        Variant("backstepping-paper-theta1", "backstepping", paper, adapted=PAPER_THETA1_LIFTED, **shared),
        Variant("adaptive-jacobian", "adaptive-jacobian", **shared),
    ]
    for kind, options in (("backstepping", paper), ("adaptive-jacobian", ())):
        variants += [
            Variant(f"{kind}-filtered", kind, options, measurement="filtered", group="measurement"),
            Variant(f"{kind}-noisy-x", kind, options, x_noise=X_NOISE, group="measurement"),
            Variant(f"{kind}-filtered-noisy-x", kind, options, measurement="filtered", x_noise=X_NOISE,
                    group="measurement"),
        ]
    variants += [Variant(f"adaptive-jacobian-kv{kv:g}", "adaptive-jacobian", (("kv", kv),), group="kv", **shared)
                 for kv in KV_SWEEP]
    variants += [Variant(f"{kind}-tuned", kind, tuple(gains.items()), group="tuned", **shared)
                 for kind, gains in TUNED_GAINS.items()]
    return tuple(variants)
