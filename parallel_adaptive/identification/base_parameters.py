"""Base parameters of a lifting: the lifted columns kept, decided at a clear gap.

The lifted regressor is stacked over seeded random states and its columns are
visited in a fixed order (Gautier & Khalil): zero columns out, then each normalized
column kept when it is farther from the span of the columns kept before it than the
tolerance. Every decision must clear a gap around the tolerance
(:func:`split_at_gap`), so that round-off, which differs between machines and BLAS
builds, cannot change the count or the columns kept. :func:`reduce_to_base` returns
a :class:`BaseParameters`; :func:`base_maps` folds it with the lifting into the
per-sample matrices ``G_s`` of the per-step regressor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ParametrizationError
from .lifting import Lifting, LiftingSetup, lifted_regressor, random_states
from .sample_batch import SampleBatch

#: Decisions of the reduction must clear this factor on both sides of their tolerance.
GAP_MARGIN = 100.0


@dataclass(frozen=True)
class Gap:
    """Where a zero/non-zero decision fell.

    Attributes:
        zero: The largest (relative) value judged zero; 0 when none was.
        nonzero: The smallest (relative) value judged non-zero; inf when none was.
    """

    zero: float
    nonzero: float

    @property
    def ratio(self) -> float:
        """``nonzero / zero``: how clearly the two sides are apart (inf if one is empty)."""
        return math.inf if self.zero == 0.0 else self.nonzero / self.zero


@dataclass(frozen=True)
class RankDecision:
    """How the base parameters were decided.

    Attributes:
        rows: Rows of the stacked regressor (random states × active joints).
        zero_columns: Gap between zero and non-zero lifted column norms, relative to the largest.
        dependence: Gap between the dependent and independent normalized columns' distances
            to the span of the columns before them.
    """

    rows: int
    zero_columns: Gap
    dependence: Gap


def split_at_gap(values: np.ndarray, tolerance: float, what: str,
                 margin: float = GAP_MARGIN) -> tuple[np.ndarray, Gap]:
    """``(values > tolerance, Gap)``, refusing values too close to the tolerance.

    A value within a factor ``margin`` of ``tolerance`` is neither clearly round-off
    nor clearly structure: which side it falls on could change with the machine.

    Raises:
        ParametrizationError: Some value lies in ``(tolerance / margin, tolerance · margin)``.
    """
    values = np.asarray(values, dtype=float)
    unclear = np.flatnonzero((values > tolerance / margin) & (values < tolerance * margin))
    if unclear.size:
        raise ParametrizationError(
            f"no clear gap in {what}: {values[unclear[0]]:.2e} lies within a factor {margin:g} of the rank "
            f"tolerance {tolerance:.1e}; change rank_tolerance, or n_samples or seed for other random states"
        )
    keep = values > tolerance
    return keep, Gap(float(values[~keep].max(initial=0.0)), float(values[keep].min(initial=math.inf)))


def _distances_to_preceding_span(columns: np.ndarray, tolerance: float) -> np.ndarray:
    """Distance of each (unit) column to the span of the columns before it.

    Gram–Schmidt, twice per column, over the columns kept so far (those farther than
    ``tolerance`` from the span before them): a fixed order, so that which column of
    a dependent set is kept does not depend on round-off.
    """
    basis = np.zeros((columns.shape[0], 0))
    distances = np.zeros(columns.shape[1])
    for k in range(columns.shape[1]):
        residual = columns[:, k].copy()
        for _ in range(2):
            residual -= basis @ (basis.T @ residual)
        distances[k] = float(np.linalg.norm(residual))
        if distances[k] > tolerance:
            basis = np.column_stack([basis, residual / distances[k]])
    return distances


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """The base parameters ``θ1 = B θ_lifted`` of a lifting.

    Attributes:
        columns: The lifted columns kept, in the lifted order (rank,).
        base_map: ``B`` (rank, n_lifted): ``W_dep = W_ind K`` folded in.
        names: One name per base parameter, e.g. ``m[BC]*l11 + m[CD]*l11``.
        rank_decision: The rows stacked and the gaps the decisions cleared.
        residual: Relative error of expressing the dependent columns by the kept ones.
        column_norms: Norms of the stacked lifted columns (n_lifted,).
        monomial_norms: Size of each monomial's coefficients in each row of the
            regressor (n_active, monomials), over the stacked states.
    """

    columns: np.ndarray
    base_map: np.ndarray
    names: tuple[str, ...]
    rank_decision: RankDecision
    residual: float
    column_norms: np.ndarray
    monomial_norms: np.ndarray

    @property
    def rank(self) -> int:
        """Number of base parameters."""
        return self.base_map.shape[0]


def _decide(W: np.ndarray, tolerance: float):
    """``(nonzero columns, independent mask among them, rank decision gaps)`` of ``W``."""
    norms = np.linalg.norm(W, axis=0)
    nonzero, zero_gap = split_at_gap(norms / max(norms.max(), 1e-300), tolerance, "the lifted column norms")
    nonzero = np.flatnonzero(nonzero)
    distances = _distances_to_preceding_span(W[:, nonzero] / norms[nonzero], tolerance)
    independent, rank_gap = split_at_gap(distances, tolerance, "the distances of the lifted columns "
                                         "to the span of the columns before them")
    return norms, nonzero, independent, zero_gap, rank_gap


def reduce_to_base(setup: LiftingSetup, lifting: Lifting, batch: SampleBatch, n_samples: int,
                   tolerance: float) -> BaseParameters:
    """Base parameters: the lifted columns independent of the columns before them.

    The lifted regressor (kinematics from ``batch``) is stacked over seeded random
    states, with at least twice as many rows as base parameters (more states are
    drawn until that holds), and decided by :func:`_decide`.
    """
    robot = setup.robot
    rng = np.random.default_rng(setup.seed + 3)
    states = random_states(robot, setup.uncertain, n_samples, rng)
    while True:
        rows = [lifted_regressor(lifting, s.q, s.v, batch.evaluate(s.q, s.v)[0], s.w, s.w_dot) for s in states]
        W = np.vstack(rows)
        norms, nonzero, independent, zero_gap, rank_gap = _decide(W, tolerance)
        rank = int(independent.sum())
        if W.shape[0] >= 2 * rank:
            break
        states += random_states(robot, setup.uncertain, -(-2 * rank // robot.n_active) - len(states), rng)
    stacked = np.array(rows).reshape(len(rows), -1, len(lifting.exponents), len(setup.inertial_names))
    columns, dependent = nonzero[independent], nonzero[~independent]
    K, residual = _relations(W, columns, dependent)
    B = np.zeros((rank, W.shape[1]))
    B[np.arange(rank), columns] = 1.0
    B[:, dependent] = K
    return BaseParameters(
        columns=columns, base_map=B, names=tuple(_base_name(row, lifting.lifted_names) for row in B),
        rank_decision=RankDecision(W.shape[0], zero_gap, rank_gap), residual=residual, column_norms=norms,
        monomial_norms=np.linalg.norm(stacked, axis=(0, 3)),
    )


#: Largest denominator of the simple ratios that the relations between columns are snapped to.
RELATION_DENOMINATOR = 24


def _relations(W: np.ndarray, columns: np.ndarray, dependent: np.ndarray) -> tuple[np.ndarray, float]:
    """``K`` with ``W_dep = W_ind K``, and the relative residual of that relation.

    By least squares, ``K`` is known only to the accuracy of the stacked samples
    times the conditioning of the independent columns (on the Delta, about 1e-8),
    and its last digits follow the round-off of the samples, which differs between
    machines. The relations of a mechanism's lifted parameters are simple ratios
    (a rod's centre of mass at half its length, one rod's gravity torque the sum of
    two others'), so each coefficient within 1e-6 of a fraction with a denominator
    up to :data:`RELATION_DENOMINATOR` is snapped to it, and the snapped ``K`` is
    kept when it explains the samples as well as the least-squares one (residual
    no more than twice as large); otherwise the least-squares ``K`` is kept.
    """
    if not dependent.size:
        return np.zeros((columns.size, 0)), 0.0
    W_ind, W_dep, scale = W[:, columns], W[:, dependent], float(np.abs(W).max())
    K = np.linalg.lstsq(W_ind, W_dep, rcond=None)[0]
    K[np.abs(K) < 1e-9 * max(1.0, float(np.abs(K).max(initial=0.0)))] = 0.0  # round-off, not relations
    residual = float(np.abs(W_ind @ K - W_dep).max() / scale)
    simple = nearest_fractions(K, RELATION_DENOMINATOR)
    snapped = np.where(np.abs(simple - K) <= 1e-6 * np.maximum(1.0, np.abs(K)), simple, K)
    snapped_residual = float(np.abs(W_ind @ snapped - W_dep).max() / scale)
    if snapped_residual <= 2.0 * residual + 1e-15:
        return snapped, snapped_residual
    return K, residual


def nearest_fractions(values: np.ndarray, denominator: int) -> np.ndarray:
    """Each entry's nearest fraction ``p/d`` with ``1 ≤ d ≤ denominator``, as a float.

    What ``Fraction(x).limit_denominator(denominator)`` gives, for all entries at
    once: for each ``d`` the nearest such fraction is ``round(x d)/d``, and the
    nearest of those is kept.
    """
    d = np.arange(1, denominator + 1, dtype=float).reshape((-1,) + (1,) * values.ndim)
    candidates = np.round(values * d) / d
    best = np.abs(candidates - values).argmin(axis=0)
    return np.take_along_axis(candidates, best[None], axis=0)[0]


def _base_name(row: np.ndarray, lifted_names) -> str:
    terms = []
    for column in np.flatnonzero(np.abs(row) > 1e-12):
        coefficient = row[column]
        name = lifted_names[column]
        if abs(coefficient - 1.0) < 1e-12:
            terms.append(f"+ {name}")
        elif abs(coefficient + 1.0) < 1e-12:
            terms.append(f"- {name}")
        else:
            terms.append(f"{'+' if coefficient > 0 else '-'} {abs(coefficient):.6g}*{name}")
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else text


def base_maps(lifting: Lifting, columns: np.ndarray) -> list[np.ndarray]:
    """The lifting and the base selection folded into one matrix ``G_s`` per sample.

    ``Y1 = Σ_s P_sᵀ Y_SL,s G_s``, with ``G_s`` (10 n_bodies, r), or row by row
    (n_active, 10 n_bodies, r) when the rows have their own supports.

    Args:
        lifting: The lifting.
        columns: The lifted columns kept as base parameters (r,).
    """
    n_pi = lifting.inertia_maps[0].shape[1]
    inverse = lifting.vandermonde_inverse  # (n_active, monomials, K)
    monomial, parameter = np.divmod(columns, n_pi)
    maps = []
    for s_index, Phi in enumerate(lifting.inertia_maps):
        # G[i, :, c] = (V_i⁻¹)_{k s} Φ_s[:, p] for the base column c = (k, p)
        G = inverse[:, monomial, s_index][:, None, :] * Phi[:, parameter][None]
        maps.append(G if lifting.row_supports is not None else G[0])
    return maps
