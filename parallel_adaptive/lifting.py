"""Lifting over uncertain lengths: how a LinearParametrization is built and checked.

The construction steps of :class:`~parallel_adaptive.LinearParametrization`, kept
apart from its per-step regressors: the inertial model (rods or general bodies),
the sample models and the Vandermonde inverse, the degree check, the pruning of
monomials that vanish, the affine kinematics, the random assembled states used by
the checks, and the base-parameter reduction (fixed column order, decided at a gap).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from . import dynamics as dyn
from .batched import SampleBatch
from .exceptions import ConvergenceError, ParametrizationError, SingularityError
from .regressors import closed_loop_slotine_li

_DYNAMIC_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


@dataclass(frozen=True)
class InertialUnit:
    """One block of inertial parameters ``π``.

    Attributes:
        kind: ``"rod"`` (one mass) or ``"body"`` (10 parameters of a joint's body).
        name: Link name (rod) or body name.
        joint: Joint id that carries it.
        rod: The rod spec for a rod.
    """

    kind: str
    name: str
    joint: int
    rod: object = None

    @property
    def size(self) -> int:
        return 1 if self.kind == "rod" else 10

    @property
    def names(self) -> list[str]:
        if self.kind == "rod":
            return [f"m[{self.name}]"]
        return [f"{n}[{self.name}]" for n in _DYNAMIC_NAMES]


def _monomial_exponents(k: int, degree: int) -> list[tuple[int, ...]]:
    exponents = [e for e in itertools.product(range(degree + 1), repeat=k) if sum(e) <= degree]
    return sorted(exponents, key=lambda e: (sum(e), tuple(-x for x in e)))


def _monomials(values: np.ndarray, exponents) -> np.ndarray:
    return np.array([np.prod(values ** np.array(e)) for e in exponents])


def _monomial_name(names, exponent) -> str:
    parts = []
    for name, power in zip(names, exponent, strict=True):
        if power == 1:
            parts.append(name)
        elif power > 1:
            parts.append(f"{name}^{power}")
    return "*".join(parts)


#: Decisions of the reduction must clear this factor on both sides of their tolerance.
GAP_MARGIN = 100.0


@dataclass(frozen=True)
class Gap:
    """Where a zero/non-zero decision fell: the largest value judged zero and the
    smallest judged non-zero (relative values; 0 or inf when a side is empty)."""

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


class _SamplePoint:
    """A model at fixed sample lengths, with its own Pinocchio data."""

    def __init__(self, robot, lengths: dict[str, float]):
        self.robot = robot.variant(lengths)
        self.data = self.robot.create_data()


class LiftingConstruction:
    """Construction and checks of the lifting (a base of LinearParametrization)."""

    # -- construction --------------------------------------------------------------
    def _inertial_units(self) -> list[InertialUnit]:
        robot = self.robot
        model = robot.model
        blueprint = robot._blueprint
        body_name = {}
        for frame in model.frames:
            if frame.type.name == "BODY" and frame.parentJoint not in body_name:
                body_name[frame.parentJoint] = frame.name
        units = []
        if self.inertia == "general":
            for j in range(1, model.njoints):
                units.append(InertialUnit("body", body_name.get(j, model.names[j]), j))
            return units
        rods = {rod.link: rod for rod in robot.description.rods}
        for rod in robot.description.rods:
            joint = model.frames[model.getFrameId(rod.link)].parentJoint
            units.append(InertialUnit("rod", rod.link, joint, rod))
        others = sorted({joint for link, (joint, inertia) in blueprint.link_inertias.items()
                         if link not in rods and inertia.mass > 0})
        for j in others:
            units.append(InertialUnit("body", body_name.get(j, model.names[j]), j))
        return units

    def _inertia_map(self, robot) -> np.ndarray:
        """Φ (10 n_bodies, n_π): dynamic parameters of the tree from π, at robot's lengths."""
        model = robot.model
        Phi = np.zeros((10 * (model.njoints - 1), len(self.inertial_names)))
        column = 0
        for unit in self.units:
            rows = slice(10 * (unit.joint - 1), 10 * unit.joint)
            if unit.kind == "rod":
                start, end = robot._blueprint.rod_points(model, unit.rod)
                from .blueprint import rod_inertia

                Phi[rows, column] = rod_inertia(1.0, start, end).toDynamicParameters()
            else:
                Phi[rows, column:column + 10] = np.eye(10)
            column += unit.size
        return Phi

    def _sample_lengths(self, count: int, rng, supports) -> np.ndarray:
        """``count`` sample lengths whose Vandermonde matrices (one per distinct row
        support) are best conditioned over 20 random draws."""
        best, best_condition = None, math.inf
        distinct = {tuple(s) for s in supports if len(s)}
        for _ in range(20):
            points = self.nominal_lengths * (1.0 + self._spread * rng.uniform(-1.0, 1.0, (count, len(self.uncertain))))
            V = np.array([_monomials(p, self.exponents) for p in points])
            condition = max((np.linalg.cond(V[:, list(s)]) for s in distinct), default=1.0)
            if condition < best_condition:
                best, best_condition = points, condition
        return best

    def _build_lifting(self, degree: int, exponents=None, supports=None) -> None:
        """Sample models, Vandermonde inverses and batch for the given monomials
        (all monomials of degree ≤ ``degree`` if None).

        ``supports`` lists, per row of the regressor (active joint), the indices of
        the monomials whose coefficients are not zero in that row (all of them if
        None). A row needs only as many sample models as its support has monomials,
        so the lifting takes ``max(largest support, k + 1)`` of them (the affine
        ``J_T`` fit needs k + 1) and solves one Vandermonde system per row.
        """
        self.degree = degree
        self.exponents = _monomial_exponents(len(self.uncertain), degree) if exponents is None else list(exponents)
        n, n_rows = len(self.exponents), self.robot.n_active
        full = supports is None
        supports = [np.arange(n)] * n_rows if full else [np.asarray(s, dtype=int) for s in supports]
        count = n if full else max(max(s.size for s in supports), len(self.uncertain) + 1)
        # the lifting over all monomials draws its points as it always has; the row-wise one from its own stream
        rng = np.random.default_rng(self._rng_seed + 1000 * degree + len(self.exponents) + (0 if full else 7919))
        points = self._sample_lengths(count, rng, supports)
        V = np.array([_monomials(p, self.exponents) for p in points])
        # coefficients of row i = inverse[i] @ samples of row i; zero outside its support
        inverse = np.zeros((n_rows, n, count))
        for i, support in enumerate(supports):
            if support.size:
                part = V[:, support]
                inverse[i, support] = np.linalg.inv(part) if part.shape[0] == part.shape[1] else np.linalg.pinv(part)
        self._vandermonde_inverse = inverse
        self._row_supports = None if full else supports
        self._samples = [_SamplePoint(self.robot, dict(zip(self.uncertain, p, strict=True))) for p in points]
        self._inertia_maps = [self._inertia_map(s.robot) for s in self._samples]
        # affine fit of J_T over the same samples: J_T(ℓ) = J_0 + Σ ℓ_i J_i
        affine = np.hstack([np.ones((len(points), 1)), points])
        self._affine_pinv = np.linalg.pinv(affine)  # (k+1, K)
        self._batch = SampleBatch([s.robot for s in self._samples], [s.data.pin for s in self._samples],
                                  self._affine_pinv, None)
        self._sample_points = points
        monomial_names = [_monomial_name(self.uncertain, e) for e in self.exponents]
        self.lifted_names = [
            f"{inertial}*{mono}" if mono else inertial for mono in monomial_names for inertial in self.inertial_names
        ]

    def _build_lifting_auto(self) -> None:
        residual = math.inf
        for degree in (1, 2, 3):
            self._build_lifting(degree)
            residual = self._lifting_residual()
            if residual <= 1e-8:
                return
        self._raise_not_polynomial(residual)

    def _raise_not_polynomial(self, residual: float):
        bad = []
        for name in self.uncertain:
            probe = self._probe_single(name)
            if probe > 1e-8:
                bad.append(f"{name} (residual {probe:.2e})")
        names = ", ".join(bad) if bad else ", ".join(self.uncertain) + " (jointly)"
        raise ParametrizationError(
            f"uncertain parameter(s) {names} do not enter the dynamics of '{self.robot.name}' as a polynomial of "
            f"degree <= {self.degree}: the lifted regressor's relative residual is {residual:.2e}"
        )

    def _probe_single(self, name: str) -> float:
        """How far the dynamics is from a quadratic in one length, the others held.

        A quadratic through three lengths (0.9, 1.0 and 1.1 × nominal) predicts a
        fourth (1.05 ×); the worst relative miss over a few random states.
        """
        index = self.uncertain.index(name)
        rng = np.random.default_rng(self._rng_seed + 7)
        nominal = self.nominal_lengths[index]
        worst = 0.0
        for state in self._random_states(3, rng):
            def direct(length, state=state):
                lengths = state.lengths.copy()
                lengths[index] = length
                return self._direct_regressor(lengths, state).ravel()

            fit = np.polyfit(nominal * np.array([0.9, 1.0, 1.1]), [direct(nominal * f) for f in (0.9, 1.0, 1.1)], 2)
            probe = direct(1.05 * nominal)
            miss = np.abs(np.polyval(fit, 1.05 * nominal) - probe).max()
            worst = max(worst, float(miss / max(np.abs(probe).max(), 1e-12)))
        return worst

    def _prune_monomials(self, n_samples: int, tolerance: float) -> list:
        """Leave out monomials whose lifted columns are identically zero.

        Their coefficient matrices vanish for every state and length (on the stacked
        random samples of the reduction), so the polynomial has no such term and the
        interpolation needs one sample model fewer per pruned monomial. The lifting
        is rebuilt and checked again; nothing is pruned when the check fails or when
        fewer samples than the affine Jacobian fit needs would remain.
        """
        norms = self._column_norms.reshape(len(self.exponents), -1).max(axis=1)
        nonzero, _ = split_at_gap(norms / max(norms.max(), 1e-300), tolerance, "the monomials' coefficient norms")
        zero = [e for e, keep in zip(self.exponents, nonzero, strict=True) if not keep]
        kept = [e for e in self.exponents if e not in zero]
        if not zero or len(kept) < len(self.uncertain) + 1:
            return []
        full = list(self.exponents)
        self._build_lifting(self.degree, kept)
        if self._lifting_residual() > 1e-8:
            self._build_lifting(self.degree, full)
            self._enable_affine_kinematics()
            return []
        self._enable_affine_kinematics()
        return zero

    def _use_row_supports(self, tolerance: float) -> bool:
        """Fewer sample models when each row of the regressor uses few monomials.

        Row i of ``Y1(ℓ) Φ(ℓ)`` is the generalized force along active joint i; its
        polynomial in the lengths often has far fewer terms than the lifting's
        monomials (on the shipped robots with proximal lengths, only ``ℓ_i`` times
        an affine function of ``ℓ``). The supports are read from the stacked
        random samples of the reduction; the lifting is rebuilt with as many sample
        models as the largest support needs and one Vandermonde system per row,
        then checked against direct evaluations as at first. The base parameters
        are kept. Nothing changes when the check fails or no model would be saved.
        """
        norms = self._row_norms
        used, _ = split_at_gap(norms / max(norms.max(), 1e-300), tolerance, "the rows' monomial norms")
        supports = [np.flatnonzero(row) for row in used]
        count = max(max(s.size for s in supports), len(self.uncertain) + 1)
        if count >= len(self.exponents):
            return False
        self._build_lifting(self.degree, self.exponents, supports)
        exact = self._lifting_residual() <= 1e-8
        if not exact:
            self._build_lifting(self.degree, self.exponents)
        self._enable_affine_kinematics()
        self._set_base_maps()
        return exact

    def _enable_affine_kinematics(self) -> None:
        """Use k+1 anchor models for the per-step kinematics when that is exact.

        Checked on fresh random states against the evaluation of every sample model;
        kept off (every sample evaluated) when the lengths move frames in a way that
        is not affine at measured angles.
        """
        batch = self._batch
        k = len(self.uncertain)
        rng = np.random.default_rng(self._rng_seed + 5)
        states = self._random_states(2, rng)
        batch.use_all_samples()
        full = [batch.evaluate(s.q, s.v) for s in states]
        # A_p and its rate the same for every sample length: the lengths do not enter them
        shared = True
        for s in states:
            A, _ = batch._rows(s.q, s.v)
            passive = A[..., self.robot.idx_v_passive]
            scale = max(1.0, float(np.abs(passive).max(initial=0.0)))
            shared = shared and float(np.abs(passive - passive[:, :, :1]).max(initial=0.0)) <= 1e-12 * scale
        # anchors that each change one length from the nominal: a frame that length
        # does not move is fetched once, from the nominal anchor
        lengths = np.vstack([self.nominal_lengths, self.nominal_lengths * (1.0 + self._spread * np.eye(k))])
        self._anchors = [self.robot.variant(dict(zip(self.uncertain, point, strict=True))) for point in lengths]
        # each anchor works in the Data of a sample model (same structure, scratch space
        # filled again by the regressor calls after the kinematics): fewer Data in cache
        anchors = (self._anchors, [s.data.pin for s in self._samples[: k + 1]], lengths)
        for shared_passive in ((True, False) if shared else (False,)):
            batch.use_affine_kinematics(self._sample_points, shared_passive=shared_passive, anchors=anchors)
            if all(self._agree(batch.evaluate(s.q, s.v), reference) for s, reference in zip(states, full, strict=True)):
                return
        batch.use_all_samples()

    @staticmethod
    def _agree(fast, reference) -> bool:
        return all(a is None or np.abs(a - b).max() <= 1e-10 * max(1.0, np.abs(b).max())
                   for a, b in zip(fast, reference, strict=True))

    # -- random states for checks ------------------------------------------------
    @dataclass
    class _State:
        lengths: np.ndarray
        q: np.ndarray
        v: np.ndarray
        w: np.ndarray
        w_dot: np.ndarray

    def _random_states(self, count: int, rng):
        """Assembled states of robots whose uncertain lengths are drawn around nominal."""
        robot = self.robot
        states = []
        attempts = 0
        while len(states) < count:
            attempts += 1
            if attempts > 20 * count:
                raise ParametrizationError(f"could not draw {count} assembled states of '{robot.name}'")
            lengths = self.nominal_lengths * (1.0 + 0.1 * rng.uniform(-1.0, 1.0, len(self.uncertain)))
            try:
                truth = robot.with_parameters(lengths=dict(zip(self.uncertain, lengths, strict=True)))
                q0 = truth.default_configuration()
                q = truth.forward_kinematics(q0[truth.idx_q_active] + rng.uniform(-0.1, 0.1, truth.n_active), q0)
                v = truth.velocity(q, rng.normal(size=truth.n_active))
            except (ConvergenceError, SingularityError):
                continue
            n = robot.n_active
            states.append(self._State(lengths, q, v, rng.normal(size=n), rng.normal(size=n)))
        return states

    def _direct_regressor(self, lengths, state) -> np.ndarray:
        """``Y1(ℓ) Φ(ℓ)`` evaluated with a model at lengths ℓ (na, n_π)."""
        sample = _SamplePoint(self.robot, dict(zip(self.uncertain, lengths, strict=True)))
        st = dyn.closed_loop_state(sample.robot, sample.data, state.q, state.v[self.robot.idx_v_active], v=state.v)
        return closed_loop_slotine_li(sample.robot, sample.data, st, state.w, state.w_dot) @ self._inertia_map(
            sample.robot
        )

    def _lifting_residual(self) -> float:
        rng = np.random.default_rng(self._rng_seed + 1)
        worst = 0.0
        for state in self._random_states(4, rng):
            lifted = self.lifted_dynamic_regressor(state.q, state.v, state.w, state.w_dot)
            direct = self._direct_regressor(state.lengths, state)
            predicted = lifted.reshape(len(lifted), len(self.exponents), -1)
            predicted = np.einsum("ikp,k->ip", predicted, _monomials(state.lengths, self.exponents))
            scale = max(np.abs(direct).max(), 1e-300)
            worst = max(worst, float(np.abs(predicted - direct).max() / scale))
        return worst

    def _check_kinematics(self):
        rng = np.random.default_rng(self._rng_seed + 2)
        worst, offset = 0.0, 0.0
        nonlinear = []
        for state in self._random_states(4, rng):
            basis = self.task_jacobian_basis(state.q)
            truth = self.robot.variant(dict(zip(self.uncertain, state.lengths, strict=True)))
            J = truth.task_jacobian(state.q)
            predicted = basis[0] + np.einsum("i,imn->mn", state.lengths, basis[1:])
            scale = max(np.abs(J).max(), 1e-300)
            worst = max(worst, float(np.abs(predicted - J).max() / scale))
            offset = max(offset, float(np.abs(basis[0]).max() / scale))
        if worst > 1e-8:
            for i, name in enumerate(self.uncertain):
                state = self._random_states(1, rng)[0]
                basis = self.task_jacobian_basis(state.q)
                lengths = self.nominal_lengths.copy()
                lengths[i] *= 1.07
                J = self.robot.variant(dict(zip(self.uncertain, lengths, strict=True))).task_jacobian(state.q)
                predicted = basis[0] + np.einsum("i,imn->mn", lengths, basis[1:])
                if np.abs(predicted - J).max() > 1e-8 * max(np.abs(J).max(), 1e-300):
                    nonlinear.append(name)
            nonlinear = nonlinear or list(self.uncertain)
        return worst, offset, nonlinear

    def _reduce(self, n_samples: int, tolerance: float) -> tuple[int, float]:
        """Base parameters: the lifted columns independent of the columns before them.

        The lifted regressor is stacked over seeded random states, with at least twice
        as many rows as base parameters (more states are drawn until that holds), and
        its columns normalized. A column is zero, and a normalized column dependent on
        the columns before it, when its norm (resp. its distance to their span) falls
        below ``tolerance``; every decision must clear a gap around the tolerance
        (:func:`split_at_gap`), so that round-off, which differs between machines and
        BLAS builds, cannot change the count or the columns kept.
        """
        rng = np.random.default_rng(self._rng_seed + 3)
        states = self._random_states(n_samples, rng)
        while True:
            rows = [self.lifted_dynamic_regressor(s.q, s.v, s.w, s.w_dot) for s in states]
            W = np.vstack(rows)
            norms = np.linalg.norm(W, axis=0)
            nonzero, zero_gap = split_at_gap(norms / max(norms.max(), 1e-300), tolerance, "the lifted column norms")
            nonzero = np.flatnonzero(nonzero)
            distances = _distances_to_preceding_span(W[:, nonzero] / norms[nonzero], tolerance)
            independent_mask, rank_gap = split_at_gap(distances, tolerance, "the distances of the lifted columns "
                                                      "to the span of the columns before them")
            rank = int(independent_mask.sum())
            if W.shape[0] >= 2 * rank:
                break
            states += self._random_states(-(-2 * rank // self.robot.n_active) - len(states), rng)
        self._column_norms = norms
        # (n_active, monomials): the size of each monomial's coefficients in each row
        stacked = np.array(rows).reshape(len(rows), -1, len(self.exponents), len(self.inertial_names))
        self._row_norms = np.linalg.norm(stacked, axis=(0, 3))
        self.base_columns = nonzero[independent_mask]
        dependent = nonzero[~independent_mask]
        self._rank_decision = RankDecision(W.shape[0], zero_gap, rank_gap)
        K = np.linalg.lstsq(W[:, self.base_columns], W[:, dependent], rcond=None)[0]  # W_dep = W_ind K
        K[np.abs(K) < 1e-9 * max(1.0, float(np.abs(K).max(initial=0.0)))] = 0.0  # round-off, not relations
        residual = 0.0
        if dependent.size:
            residual = float(np.abs(W[:, self.base_columns] @ K - W[:, dependent]).max() / np.abs(W).max())
        n_lifted = W.shape[1]
        B = np.zeros((rank, n_lifted))
        B[np.arange(rank), self.base_columns] = 1.0
        B[:, dependent] = K
        self.base_map = B  # θ1 = B θ_lifted
        self._set_base_maps()
        self.dynamic_parameter_names = [self._base_name(i) for i in range(rank)]
        return rank, residual

    def _set_base_maps(self) -> None:
        """``Y1 = Σ_s P_sᵀ Y_SL,s G_s``: the lifting and the base selection folded into
        one matrix per sample, row by row when the rows have their own supports."""
        n_pi = len(self.inertial_names)
        inverse = self._vandermonde_inverse  # (n_active, monomials, K)
        monomial, parameter = np.divmod(self.base_columns, n_pi)
        maps = []
        for s_index, Phi in enumerate(self._inertia_maps):
            # G[i, :, c] = (V_i⁻¹)_{k s} Φ_s[:, p] for the base column c = (k, p)
            G = inverse[:, monomial, s_index][:, None, :] * Phi[:, parameter][None]
            maps.append(G if self._row_supports is not None else G[0])
        self._batch.set_base_maps(maps)

    def _base_name(self, row: int) -> str:
        terms = []
        for column in np.flatnonzero(np.abs(self.base_map[row]) > 1e-12):
            coefficient = self.base_map[row, column]
            name = self.lifted_names[column]
            if abs(coefficient - 1.0) < 1e-12:
                terms.append(f"+ {name}")
            elif abs(coefficient + 1.0) < 1e-12:
                terms.append(f"- {name}")
            else:
                terms.append(f"{'+' if coefficient > 0 else '-'} {abs(coefficient):.6g}*{name}")
        text = " ".join(terms)
        return text[2:] if text.startswith("+ ") else text
