"""What Zou & Schueller's Section 4 fixes: the robot, the scenarios, the gains and the 14-entry θ1.

The paper's ``θ1`` (Section 4.1) lists 14 products of a rod mass and a monomial of
the proximal lengths ``(l11, l21)``. Each is one lifted parameter of the five-bar's
:class:`~parallel_adaptive.LinearParametrization` (rods over ``l11, l21``), so
``LinearParametrization(nominal, ["l11", "l21"], adapted=PAPER_THETA1_LIFTED)``
adapts them with the paper's gradient law. The links are AB = 1, BC = 2, CD = 3,
DE = 4 (paper Fig. 1).
"""

from __future__ import annotations

#: The paper's comparison (Section 4.2).
PAPER_ROBOT = "five_bar"
PAPER_SCENARIOS = ("setpoint", "circle")
PAPER_CONTROLLERS = ("backstepping", "adaptive-jacobian")

#: The paper's θ1, in its order: (the paper's symbol, the lifted parameter's name).
PAPER_THETA1: tuple[tuple[str, str], ...] = (
    ("m1 l11^2", "m[AB]*l11^2"), ("m2 l11^2", "m[BC]*l11^2"), ("m3 l11^2", "m[CD]*l11^2"),
    ("m2 l11 l21", "m[BC]*l11*l21"), ("m3 l11 l21", "m[CD]*l11*l21"),
    ("m1 l11", "m[AB]*l11"), ("m2 l11", "m[BC]*l11"), ("m3 l11", "m[CD]*l11"),
    ("m2 l21^2", "m[BC]*l21^2"), ("m3 l21^2", "m[CD]*l21^2"), ("m4 l21^2", "m[DE]*l21^2"),
    ("m2 l21", "m[BC]*l21"), ("m3 l21", "m[CD]*l21"), ("m4 l21", "m[DE]*l21"),
)
#: The lifted parameters' names of :data:`PAPER_THETA1`, the ``adapted`` argument of the paper's law.
PAPER_THETA1_LIFTED: tuple[str, ...] = tuple(lifted for _, lifted in PAPER_THETA1)

#: Weight ``w`` of the torque total variation in the cost of the gain search
#: (:mod:`~parallel_adaptive.experiments.tuning`).
TUNING_TORQUE_WEIGHT = 1.0

#: Gains found by the gain search of ``benchmarks/paper_tuning.py`` (docs/results.md),
#: by controller: the backstepping law's raw gains and the contrast's.
TUNED_GAINS: dict[str, dict[str, float]] = {
    "backstepping": {"k1": 1.0, "k2": 0.5, "beta1": 4.0, "beta2": 0.015625},
    "adaptive-jacobian": {"alpha": 0.5, "kp": 1.0, "kv": 0.5, "k": 1.0, "ld": 1.0, "lk": 512.0},
}
