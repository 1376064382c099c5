"""One gain search for every controller: a pattern search on a stated cost, run through campaigns.

The cost of a controller's gains ``g`` over the scenarios ``s`` (the paper's set
point and circle) is

.. code-block:: text

    J(g) = Σ_s [ E_s(g) / E_s° + w · TV_s(g) / TV_s° ]

with ``E = ∫|e| dt``, ``TV`` the torques' total variation (summed over the
actuators), ``°`` a reference run (the backstepping law at the paper's gains) and
``w`` the torque weight (1: a 10 % smoother torque is worth a 10 % smaller error).
A run that does not complete costs ``∞``.

The search (:func:`tune`) starts from given gains and, at each move, evaluates every
gain multiplied by each of ``factors`` (¼, ½, 2, 4) with the others held, and moves
to the best one if it lowers ``J`` by at least ``tolerance`` (1 %) of the current
value; it stops when no candidate does or after ``max_moves`` moves. Each move's
candidates are one campaign per scenario (:func:`~parallel_adaptive.run_campaign`,
one draw of the ``around`` set, no perturbation), so they run in parallel on any
executor and give the same numbers everywhere. Points already evaluated are not run
again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..exceptions import InvalidInputError
from .campaigns.spec import ControllerSpec

#: Multipliers of one gain tried at each move.
FACTORS = (0.25, 0.5, 2.0, 4.0)


@dataclass(frozen=True)
class Measured:
    """One controller's runs on the scenarios.

    Attributes:
        integral_error: ``∫|e| dt`` per scenario [m s].
        torque_variation: Torque total variation per scenario [N·m or N].
        completed: Whether every run completed.
    """

    integral_error: dict[str, float]
    torque_variation: dict[str, float]
    completed: bool


@dataclass(frozen=True)
class TuningCost:
    """``J = Σ_s E_s/E_s° + w TV_s/TV_s°`` (see the module).

    Attributes:
        reference: The reference runs ``°`` (the backstepping law at the paper's gains).
        torque_weight: ``w``.
    """

    reference: Measured
    torque_weight: float = 1.0

    def __call__(self, measured: Measured) -> float:
        """The cost of measured runs; ``inf`` when one did not complete."""
        if not measured.completed:
            return math.inf
        total = 0.0
        for scenario, reference in self.reference.integral_error.items():
            error, variation = measured.integral_error[scenario], measured.torque_variation[scenario]
            if not (math.isfinite(error) and math.isfinite(variation)):
                return math.inf
            total += error / reference + self.torque_weight * variation / self.reference.torque_variation[scenario]
        return total


@dataclass
class TuningResult:
    """A finished search.

    Attributes:
        kind: The controller.
        start: The gains it started from.
        best: The gains it ended on.
        cost: ``J(best)``.
        start_cost: ``J(start)``.
        moves: ``(gain, factor, J)`` of each move made.
        evaluations: ``(gains, J)`` of every point evaluated, in order.
        measured: The runs of ``best``.
    """

    kind: str
    start: dict[str, float]
    best: dict[str, float]
    cost: float
    start_cost: float
    moves: list[tuple[str, float, float]] = field(default_factory=list)
    evaluations: list[tuple[dict[str, float], float]] = field(default_factory=list)
    measured: Measured | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain values, for JSON."""
        return {
            "kind": self.kind, "start": self.start, "best": self.best, "cost": self.cost,
            "start_cost": self.start_cost, "moves": [list(move) for move in self.moves],
            "evaluations": [{"gains": gains, "cost": cost} for gains, cost in self.evaluations],
            "measured": None if self.measured is None else {
                "integral_error": self.measured.integral_error, "torque_variation": self.measured.torque_variation,
                "completed": self.measured.completed},
        }


def label(kind: str, gains: Mapping[str, float]) -> str:
    """The campaign label of a controller with these options (``backstepping:k1=2,k2=1,...``)."""
    return ControllerSpec(kind, tuple((name, float(value)) for name, value in gains.items())).label


def measure(points: Iterable[tuple[str, Mapping[str, float]]], scenarios: Iterable[str], *,
            robot: str = "five_bar", around: str = "actual", duration: float | None = None,
            executor: Any = None, workers: int | None = None) -> list[Measured]:
    """Run each ``(kind, gains)`` on each scenario (one campaign per scenario), in parallel.

    Args:
        points: Controllers and their options (keyword arguments of their classes).
        scenarios: Scenarios of the robot's sidecar.
        robot: Robot name.
        around: The parameter set of the plant (one draw, no perturbation).
        duration: Simulated time [s]; each scenario's own if None.
        executor: As for :func:`~parallel_adaptive.run_campaign`.
        workers: Size of the local pool.

    Returns:
        One :class:`Measured` per point, in order.
    """
    from .campaigns.run import run_campaign

    points = [(kind, dict(gains)) for kind, gains in points]
    labels = list(dict.fromkeys(label(kind, gains) for kind, gains in points))
    rows = {}
    for scenario in scenarios:
        result = run_campaign(robot, 1, labels, scenario, around=around, duration=duration, executor=executor,
                              workers=workers, progress=False, report=False)
        rows[scenario] = {row["controller"]: row for row in result.rows}
    measured = []
    for kind, gains in points:
        name = label(kind, gains)
        mine = {scenario: rows[scenario][name] for scenario in rows}
        measured.append(Measured(
            integral_error={s: float(row["integral_error"]) for s, row in mine.items()},
            torque_variation={s: float(row["torque_variation_all"]) for s, row in mine.items()},
            completed=all(row["status"] == "completed" for row in mine.values()),
        ))
    return measured


def tune(kind: str, start: Mapping[str, float], cost: TuningCost, *, robot: str = "five_bar",
         around: str = "actual", factors: Iterable[float] = FACTORS, max_moves: int = 8, tolerance: float = 0.01,
         duration: float | None = None, executor: Any = None, workers: int | None = None,
         log: Callable[[str], None] | None = None) -> TuningResult:
    """Pattern search of a controller's gains on ``cost`` (see the module).

    Args:
        kind: A controller name.
        start: The gains to start from; every one is searched (positive numbers).
        cost: The cost; its reference names the scenarios.
        robot: Robot name.
        around: The plant's parameter set.
        factors: Multipliers tried for each gain at each move.
        max_moves: Moves at most.
        tolerance: Smallest relative decrease of ``J`` that makes a move.
        duration: Simulated time [s]; each scenario's own if None.
        executor: As for :func:`~parallel_adaptive.run_campaign`.
        workers: Size of the local pool.
        log: Called with one line per move.

    Raises:
        InvalidInputError: A start gain is not a positive number, or no factor other than 1.
    """
    current = {name: float(value) for name, value in start.items()}
    for name, value in current.items():
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"the start gain {name} = {value!r} must be a positive number")
    factors = [float(f) for f in factors if float(f) != 1.0]
    if not factors:
        raise InvalidInputError("give at least one factor other than 1 to search the gains with")
    scenarios = list(cost.reference.integral_error)
    seen: dict[str, tuple[float, Measured]] = {}
    result = TuningResult(kind, dict(current), dict(current), math.inf, math.inf)

    def evaluate(candidates: list[dict[str, float]]) -> None:
        new = [gains for gains in candidates if label(kind, gains) not in seen]
        new = list({label(kind, gains): gains for gains in new}.values())
        if new:
            for gains, measured in zip(new, measure([(kind, g) for g in new], scenarios, robot=robot, around=around,
                                                    duration=duration, executor=executor, workers=workers),
                                       strict=True):
                seen[label(kind, gains)] = (cost(measured), measured)
                result.evaluations.append((gains, seen[label(kind, gains)][0]))

    evaluate([current])
    value, measured = seen[label(kind, current)]
    result.start_cost = value
    for _ in range(max_moves):
        moves = [(name, factor, {**current, name: current[name] * factor}) for name in current for factor in factors]
        evaluate([gains for *_, gains in moves])
        name, factor, gains = min(moves, key=lambda move: seen[label(kind, move[2])][0])
        best, best_measured = seen[label(kind, gains)]
        if not best < value * (1.0 - tolerance):
            break
        current, value, measured = gains, best, best_measured
        result.moves.append((name, factor, value))
        if log is not None:
            log(f"{kind}: {name} x {factor:g} -> J = {value:.4f} ({label(kind, current)})")
    result.best, result.cost, result.measured = current, value, measured
    return result
