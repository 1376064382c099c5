"""The controllers the command line, the paper's reproduction and campaigns know by name.

One table: each name, its class, and whether it adapts on a
:class:`~parallel_adaptive.LinearParametrization` (built from the scenario's nominal
model) or uses a fixed model (the nominal robot itself).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

from ..exceptions import NameNotFoundError
from .adaptive import AdaptiveBackstepping, AdaptiveJacobian
from .gains import Gains
from .model_based import ComputedTorque, PDGravity


@dataclass(frozen=True)
class ControllerKind:
    """A controller known by name.

    Attributes:
        name: Its name on the command line and in sidecars, e.g. ``"backstepping"``.
        cls: Its class.
        adaptive: Built on a parametrization (True) or on a robot (False).
    """

    name: str
    cls: type
    adaptive: bool

    @property
    def scale_free(self) -> bool:
        """Whether the class takes scale-free gains (``gains=Gains(...)``)."""
        return "gains" in inspect.signature(self.cls.__init__).parameters

    @property
    def options(self) -> tuple[str, ...]:
        """Numeric keyword arguments of the class that a user may set (gains and settings).

        For a class with scale-free gains, the fields of :class:`~parallel_adaptive.Gains`
        (``bandwidth``, ``damping``, ``adaptation``, ``kinematic_adaptation``) too.
        """
        skipped = {"self", "parametrization", "robot", "theta1_0", "theta7_0", "gains"}
        names = tuple(p for p in inspect.signature(self.cls.__init__).parameters if p not in skipped)
        return names + (GAIN_FIELDS if self.scale_free else ())


#: The settings of :class:`~parallel_adaptive.Gains`, and the paper's raw gains of the backstepping law.
GAIN_FIELDS: tuple[str, ...] = tuple(Gains().as_dict())
RAW_GAINS: tuple[str, ...] = ("k1", "k2", "beta1", "beta2")
#: The paper's gains (Zou & Schueller, Section 4), which ``reproduce`` uses.
PAPER_GAINS: dict[str, float] = {"k1": 1.0, "k2": 1.0, "beta1": 1.0, "beta2": 1.0}

_KINDS = (
    ControllerKind("backstepping", AdaptiveBackstepping, adaptive=True),
    ControllerKind("adaptive-jacobian", AdaptiveJacobian, adaptive=True),
    ControllerKind("computed-torque", ComputedTorque, adaptive=False),
    ControllerKind("pd-gravity", PDGravity, adaptive=False),
)

#: Controller names, in the order the documentation lists them.
CONTROLLERS: tuple[str, ...] = tuple(kind.name for kind in _KINDS)


def controller_kind(name: str) -> ControllerKind:
    """The controller called ``name``.

    Raises:
        NameNotFoundError: No controller has that name (the message lists them).
    """
    for kind in _KINDS:
        if kind.name == name:
            return kind
    raise NameNotFoundError("controller", name, list(CONTROLLERS), "parallel_adaptive")
