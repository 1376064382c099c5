"""Lifting over uncertain lengths: the sample models, the lifted regressor, the check.

The construction steps of :class:`~parallel_adaptive.LinearParametrization` that
make and check a lifting, as functions of a :class:`LiftingSetup` (whose inertial
model, the parameters ``π`` and their map ``Φ(ℓ)`` to Pinocchio's, is
:mod:`~parallel_adaptive.identification.inertial_model`; its names can be imported
from here too):

* :func:`build_lifting`: the sample models at fixed lengths and the Vandermonde
  inverse (one system, or one per row of the regressor), a :class:`Lifting`;
* :func:`lifted_regressor`: ``[Y_1 … Y_K]`` from the samples' regressors;
* :func:`random_states`: assembled states of robots with random lengths, for the checks;
* :func:`fit_lifting`: the lowest degree whose lifting reproduces direct evaluations.

The base-parameter reduction is in :mod:`parallel_adaptive.identification.base_parameters`; the
check of the affine ``J_T`` and the checked choices of the fast paths are in
:mod:`parallel_adaptive.identification.lifting_checks`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import reduced as dyn
from ..dynamics.regressors import closed_loop_slotine_li
from ..exceptions import ConvergenceError, ParametrizationError, SingularityError
from ..model.closed_loop import ClosedLoopData
from ..validation import check_vector
from .inertial_model import InertialUnit, inertia_map, inertial_parameters, inertial_units
from .sample_batch import SampleBatch
from .sample_batch_modes import EVERY_SAMPLE, KinematicsMode

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot

__all__ = [
    "EXACT",
    "InertialUnit",
    "Lifting",
    "LiftingSetup",
    "RandomState",
    "SampleModel",
    "build_lifting",
    "checked_residual",
    "direct_regressor",
    "fit_lifting",
    "inertia_map",
    "inertial_parameters",
    "inertial_units",
    "lifted_regressor",
    "lifting_residual",
    "monomial_exponents",
    "monomial_name",
    "monomials",
    "random_states",
    "sample_batch",
]


#: Relative residual below which a lifting (or the affine ``J_T``) counts as exact.
EXACT = 1e-8


def monomial_exponents(k: int, degree: int) -> list[tuple[int, ...]]:
    """Exponents of the monomials of degree ≤ ``degree`` in k lengths, by degree."""
    exponents = [e for e in itertools.product(range(degree + 1), repeat=k) if sum(e) <= degree]
    return sorted(exponents, key=lambda e: (sum(e), tuple(-x for x in e)))


def monomials(values: np.ndarray, exponents: Iterable[Sequence[int]]) -> np.ndarray:
    """The monomials ``ℓ^α`` of the lengths ``values``, one per exponent."""
    return np.array([np.prod(values ** np.array(e)) for e in exponents])


def monomial_name(names: Sequence[str], exponent: Sequence[int]) -> str:
    """E.g. ``"l11*l21^2"``; ``""`` for the constant monomial."""
    parts = []
    for name, power in zip(names, exponent, strict=True):
        if power == 1:
            parts.append(name)
        elif power > 1:
            parts.append(f"{name}^{power}")
    return "*".join(parts)


@dataclass(frozen=True, eq=False)
class LiftingSetup:
    """What every lifting of one parametrization shares.

    Attributes:
        robot: The nominal robot.
        uncertain: The uncertain lengths' names.
        units: The inertial model (:func:`inertial_units`).
        spread: Relative spread of the sample lengths around the nominal.
        seed: Seed of every random draw of the construction (each step its own stream).
    """

    robot: ParallelRobot
    uncertain: tuple[str, ...]
    units: tuple[InertialUnit, ...]
    spread: float
    seed: int

    @property
    def nominal_lengths(self) -> np.ndarray:
        """The nominal robot's uncertain lengths (k,) [m]."""
        return np.array([self.robot.parameters[n] for n in self.uncertain])

    @property
    def inertial_names(self) -> list[str]:
        """Names of the inertial parameters ``π``, unit by unit."""
        return [name for unit in self.units for name in unit.names]

    def variant(self, lengths: Iterable[float]) -> ParallelRobot:
        """The nominal robot with the uncertain lengths set to ``lengths`` (k,)."""
        return self.robot.variant(dict(zip(self.uncertain, lengths, strict=True)))


@dataclass(frozen=True, eq=False)
class SampleModel:
    """A model at fixed sample lengths, with its own data."""

    robot: ParallelRobot
    data: ClosedLoopData


@dataclass(frozen=True, eq=False)
class Lifting:
    """Sample models and the Vandermonde inverse that recovers ``Y_k`` from them.

    Attributes:
        degree: Polynomial degree in the uncertain lengths.
        exponents: The monomials ``α_k`` of the lifting, in the lifted order.
        points: Sample lengths (K, k).
        samples: One model and data per sample point.
        inertia_maps: ``Φ(ℓ^(s))`` of each sample (10 n_bodies, n_π).
        vandermonde_inverse: (n_active, monomials, K): row i's coefficients are
            ``vandermonde_inverse[i] @`` the samples' row i (zero outside its support).
        row_supports: Per row, the monomials it uses (one system per row), or None
            (one system over all monomials; every row's inverse is the same).
        lifted_names: Names of the lifted parameters ``ℓ^α π``.
    """

    degree: int
    exponents: tuple[tuple[int, ...], ...]
    points: np.ndarray
    samples: tuple[SampleModel, ...]
    inertia_maps: tuple[np.ndarray, ...]
    vandermonde_inverse: np.ndarray
    row_supports: tuple[np.ndarray, ...] | None
    lifted_names: tuple[str, ...]


def _sample_lengths(setup: LiftingSetup, count: int, exponents, rng, supports) -> np.ndarray:
    """``count`` sample lengths, the best conditioned of 20 random draws.

    The condition is the worst of the Vandermonde matrices, one per distinct row support.
    """
    best, best_condition = None, math.inf
    distinct = {tuple(s) for s in supports if len(s)}
    nominal = setup.nominal_lengths
    for _ in range(20):
        points = nominal * (1.0 + setup.spread * rng.uniform(-1.0, 1.0, (count, len(setup.uncertain))))
        V = np.array([monomials(p, exponents) for p in points])
        condition = max((np.linalg.cond(V[:, list(s)]) for s in distinct), default=1.0)
        if condition < best_condition:
            best, best_condition = points, condition
    return best


def build_lifting(setup: LiftingSetup, degree: int, exponents: Iterable[tuple[int, ...]] | None = None,
                  supports: Sequence[ArrayLike] | None = None) -> Lifting:
    """Sample models and Vandermonde inverses for the given monomials.

    ``exponents`` are the monomials, all those of degree ≤ ``degree`` if None.
    ``supports`` lists, per row of the regressor (active joint), the indices of the
    monomials whose coefficients are not zero in that row (all of them if None). A
    row needs only as many sample models as its support has monomials, so the
    lifting takes ``max(largest support, k + 1)`` of them (the affine ``J_T`` fit
    needs k + 1) and solves one Vandermonde system per row.
    """
    k = len(setup.uncertain)
    exponents = tuple(monomial_exponents(k, degree) if exponents is None else exponents)
    n, n_rows = len(exponents), setup.robot.n_active
    full = supports is None
    supports = [np.arange(n)] * n_rows if full else [np.asarray(s, dtype=int) for s in supports]
    count = n if full else max(max(s.size for s in supports), k + 1)
    # the lifting over all monomials draws its points as it always has; the row-wise one from its own stream
    rng = np.random.default_rng(setup.seed + 1000 * degree + n + (0 if full else 7919))
    points = _sample_lengths(setup, count, exponents, rng, supports)
    V = np.array([monomials(p, exponents) for p in points])
    inverse = np.zeros((n_rows, n, count))
    for i, support in enumerate(supports):
        if support.size:
            part = V[:, support]
            inverse[i, support] = np.linalg.inv(part) if part.shape[0] == part.shape[1] else np.linalg.pinv(part)
    samples = []
    for p in points:
        robot = setup.variant(p)
        samples.append(SampleModel(robot, robot.create_data()))
    names = [monomial_name(setup.uncertain, e) for e in exponents]
    lifted = tuple(f"{inertial}*{mono}" if mono else inertial for mono in names for inertial in setup.inertial_names)
    return Lifting(degree, exponents, points, tuple(samples), tuple(inertia_map(s.robot, setup.units) for s in samples),
                   inverse, None if full else tuple(supports), lifted)


def sample_batch(lifting: Lifting, mode: KinematicsMode = EVERY_SAMPLE,
                 base_maps: Sequence[np.ndarray] | None = None) -> SampleBatch:
    """The lifting's sample models batched (:class:`~parallel_adaptive.identification.sample_batch.SampleBatch`).

    Args:
        lifting: The lifting whose sample models (and their data) are batched.
        mode: How the batch evaluates the kinematics.
        base_maps: The per-sample matrices ``G_s`` of the regressor
            (:func:`~parallel_adaptive.identification.base_parameters.base_maps`), or
            None for a batch that evaluates the kinematics only.
    """
    return SampleBatch([s.robot for s in lifting.samples], [s.data.pin for s in lifting.samples], lifting.points,
                       mode, base_maps)


def lifted_regressor(lifting: Lifting, q: np.ndarray, v: np.ndarray, dependency: np.ndarray, w: ArrayLike,
                     w_dot: ArrayLike) -> np.ndarray:
    """Lifted regressor (n_active, n_lifted) at the measured (q, v) from the samples' ``[P | Ṗ]``.

    ``dependency`` (K, nv, 2 n_active) is the samples' ``[P | Ṗ]``
    (:meth:`~parallel_adaptive.identification.sample_batch.SampleBatch.evaluate`); each
    sample's ``Pᵀ Y_SL Φ`` is evaluated and the Vandermonde systems solved for the
    coefficients ``Y_k``. ``w`` and ``w_dot`` (n_active,) are checked.
    """
    robot = lifting.samples[0].robot
    na = robot.n_active
    w, w_dot = check_vector(w, na, "w"), check_vector(w_dot, na, "w_dot")
    v_active = v[robot.idx_v_active]
    samples = []
    for s, (sample, Phi) in enumerate(zip(lifting.samples, lifting.inertia_maps, strict=True)):
        state = dyn.ClosedLoopState(q=q, v=v, v_active=v_active, P=dependency[s, :, :na], Pdot=dependency[s, :, na:],
                                    sigma_bound=float("nan"))
        samples.append(closed_loop_slotine_li(sample.robot, sample.data, state, w, w_dot) @ Phi)
    inverse = lifting.vandermonde_inverse  # (na, monomials, K)
    if lifting.row_supports is None:  # one system for all rows (K, na, nπ)
        coefficients = np.tensordot(inverse[0], np.array(samples), axes=(1, 0))
    else:  # row i: its monomials' coefficients from its own system
        coefficients = np.einsum("iks,sip->kip", inverse, np.array(samples))
    return np.concatenate(list(coefficients), axis=1)


@dataclass(frozen=True, eq=False)
class RandomState:
    """An assembled state of a robot whose uncertain lengths are ``lengths``, with a reference."""

    lengths: np.ndarray
    q: np.ndarray
    v: np.ndarray
    w: np.ndarray
    w_dot: np.ndarray


def random_states(robot: ParallelRobot, uncertain: Sequence[str], count: int,
                  rng: np.random.Generator) -> list[RandomState]:
    """Assembled states of robots with random lengths, velocities and references.

    The uncertain lengths are drawn ±10 % around the robot's, the active
    coordinates ±0.1 around the default configuration at those lengths; states that
    do not assemble, or are singular, are drawn again.

    Raises:
        ParametrizationError: Fewer than ``count`` assembled in ``20 count`` attempts.
    """
    nominal = np.array([robot.parameters[n] for n in uncertain])
    states = []
    attempts = 0
    while len(states) < count:
        attempts += 1
        if attempts > 20 * count:
            raise ParametrizationError(f"could not draw {count} assembled states of '{robot.name}'")
        lengths = nominal * (1.0 + 0.1 * rng.uniform(-1.0, 1.0, len(uncertain)))
        try:
            truth = robot.with_parameters(lengths=dict(zip(uncertain, lengths, strict=True)))
            q0 = truth.default_configuration()
            q = truth.forward_kinematics(q0[truth.idx_q_active] + rng.uniform(-0.1, 0.1, truth.n_active), q0)
            v = truth.velocity(q, rng.normal(size=truth.n_active))
        except (ConvergenceError, SingularityError):
            continue
        n = robot.n_active
        states.append(RandomState(lengths, q, v, rng.normal(size=n), rng.normal(size=n)))
    return states


def direct_regressor(setup: LiftingSetup, lengths: Iterable[float], state: RandomState) -> np.ndarray:
    """``Y1(ℓ) Φ(ℓ)`` evaluated with a model at lengths ℓ (na, n_π)."""
    robot = setup.variant(lengths)
    data = robot.create_data()
    st = dyn.closed_loop_state(robot, data, state.q, state.v[setup.robot.idx_v_active], v=state.v)
    return closed_loop_slotine_li(robot, data, st, state.w, state.w_dot) @ inertia_map(robot, setup.units)


def lifting_residual(setup: LiftingSetup, lifting: Lifting, batch: SampleBatch) -> float:
    """Worst relative error of the lifted regressor against direct evaluations.

    On fresh random states (each at its own lengths), with the kinematics from ``batch``.
    """
    worst = 0.0
    for state in random_states(setup.robot, setup.uncertain, 4, np.random.default_rng(setup.seed + 1)):
        dependency, _ = batch.evaluate(state.q, state.v)
        lifted = lifted_regressor(lifting, state.q, state.v, dependency, state.w, state.w_dot)
        direct = direct_regressor(setup, state.lengths, state)
        predicted = lifted.reshape(len(lifted), len(lifting.exponents), -1)
        predicted = np.einsum("ikp,k->ip", predicted, monomials(state.lengths, lifting.exponents))
        scale = max(np.abs(direct).max(), 1e-300)
        worst = max(worst, float(np.abs(predicted - direct).max() / scale))
    return worst


def checked_residual(setup: LiftingSetup, lifting: Lifting) -> float:
    """:func:`lifting_residual` with every sample model's own kinematics."""
    return lifting_residual(setup, lifting, sample_batch(lifting))


def fit_lifting(setup: LiftingSetup, degree: int | None = None) -> tuple[Lifting, float]:
    """The lifting of the given degree, or of the lowest of 1, 2, 3 that is exact, and its residual.

    The residual is :func:`checked_residual`'s; exact means at most :data:`EXACT`.

    Raises:
        ParametrizationError: No degree is exact; names the lengths that do not
            enter polynomially and gives the residual. Its ``refused`` attribute
            holds those names (empty when only their combination fails).
    """
    for d in (1, 2, 3) if degree is None else (int(degree),):
        lifting = build_lifting(setup, d)
        residual = checked_residual(setup, lifting)
        if residual <= EXACT:
            return lifting, residual
    bad = [f"{name} (residual {probe:.2e})" for name in setup.uncertain
           if (probe := _quadratic_miss(setup, name)) > EXACT]
    names = ", ".join(bad) if bad else ", ".join(setup.uncertain) + " (jointly)"
    error = ParametrizationError(
        f"uncertain parameter(s) {names} do not enter the dynamics of '{setup.robot.name}' as a polynomial of "
        f"degree <= {lifting.degree}: the lifted regressor's relative residual is {residual:.2e}"
    )
    error.refused = tuple(name for name in setup.uncertain if any(b.startswith(f"{name} ") for b in bad))
    raise error


def _quadratic_miss(setup: LiftingSetup, name: str) -> float:
    """How far the dynamics is from a quadratic in one length, the others held.

    A quadratic through three lengths (0.9, 1.0 and 1.1 × nominal) predicts a
    fourth (1.05 ×); the worst relative miss over a few random states.
    """
    index = setup.uncertain.index(name)
    nominal = setup.nominal_lengths[index]
    worst = 0.0
    for state in random_states(setup.robot, setup.uncertain, 3, np.random.default_rng(setup.seed + 7)):
        def direct(length: float, state: RandomState = state) -> np.ndarray:
            lengths = state.lengths.copy()
            lengths[index] = length
            return direct_regressor(setup, lengths, state).ravel()

        fit = np.polyfit(nominal * np.array([0.9, 1.0, 1.1]), [direct(nominal * f) for f in (0.9, 1.0, 1.1)], 2)
        probe = direct(1.05 * nominal)
        miss = np.abs(np.polyval(fit, 1.05 * nominal) - probe).max()
        worst = max(worst, float(miss / max(np.abs(probe).max(), 1e-12)))
    return worst
