"""LinearParametrization: regressors that are linear in well-chosen parameters.

The controllers need ``M1 ẇ + C1 w + G1 = Y1 θ1`` and ``J_T v_a = Y7 θ7`` where
``Y1`` and ``Y7`` depend only on measured signals and *known* parameters. Lengths
that are uncertain enter the dynamics polynomially (at measured angles), so the
regressor computed with nominal lengths is wrong whenever they are. The remedy is
*lifting* (``docs/dynamics.md``):

1. The inertial parameters ``π`` are either one mass per uniform rod plus 10
   parameters per other body (``inertia="rods"``) or Pinocchio's 10 per body
   (``inertia="general"``).
2. At measured (q, v), ``Y1(ℓ) Φ(ℓ)`` is a polynomial of degree d in the uncertain
   lengths ``ℓ``: ``Σ_k ℓ^{α_k} Y_k``. Evaluating it at ``K`` fixed sample lengths and
   solving the Vandermonde system gives every ``Y_k``; the lifted regressor is
   ``[Y_1 … Y_K]`` and its parameters are ``ℓ^{α_k} π``.
3. Columns that are zero or dependent for every state and every length are
   removed by a pivoted QR on stacked random samples (Gautier & Khalil), leaving
   base parameters ``θ1 = B θ_lifted``.

``J_T`` is affine in the uncertain lengths at measured angles:
``J_T = J_0 + Σ_i ℓ_i J_i``; ``Y7 = [J_1 v_a … J_k v_a]`` and ``θ7 = ℓ``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from . import dynamics as dyn
from . import kinematics as kin
from .batched import SampleBatch
from .exceptions import (
    ConvergenceError,
    InvalidInputError,
    NameNotFoundError,
    ParametrizationError,
    SingularityError,
)
from .regressors import closed_loop_slotine_li


@dataclass
class ParametrizationEvaluation:
    """State-dependent quantities shared by the regressors of one control step.

    Attributes:
        q, v, v_active: The measured state.
        P, Pdot: Dependency matrix and its rate of each sample model (K, nv, n_active).
        jacobian_basis: ``[J_0, …, J_k]`` (k+1, task_dim, n_active), or None.
        jacobian_rate_basis: Their time derivatives along the motion, same shape.
    """

    q: np.ndarray
    v: np.ndarray
    v_active: np.ndarray
    P: np.ndarray
    Pdot: np.ndarray
    jacobian_basis: np.ndarray | None
    jacobian_rate_basis: np.ndarray | None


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


@dataclass(frozen=True)
class ParametrizationReport:
    """What the checks at construction found.

    Attributes:
        degree: Polynomial degree of the dynamics in the uncertain lengths.
        lifting_residual: Worst relative error of the lifted regressor on fresh samples.
        n_lifted: Number of lifted parameters before reduction.
        rank: Number of base parameters (numerical rank of the stacked regressor).
        rank_tolerance: Relative tolerance of that rank decision.
        reduction_residual: Relative error of expressing dependent columns by base ones.
        kinematic_residual: Worst relative error of the affine ``J_T`` model.
        kinematic_offset: Largest relative size of ``J_0`` (0 when ``J_T = Y7 θ7`` exactly).
        nonlinear_kinematic: Uncertain parameters that do not enter ``J_T`` affinely.
        pruned_monomials: Monomials whose coefficients are identically zero, left out
            of the lifting (one sample model fewer each), e.g. ``("1",)``.
    """

    degree: int
    lifting_residual: float
    n_lifted: int
    rank: int
    rank_tolerance: float
    reduction_residual: float
    kinematic_residual: float
    kinematic_offset: float
    nonlinear_kinematic: tuple[str, ...]
    pruned_monomials: tuple[str, ...] = ()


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


class _SamplePoint:
    """A model at fixed sample lengths, with its own Pinocchio data."""

    def __init__(self, robot, lengths: dict[str, float]):
        self.robot = robot.variant(lengths)
        self.data = self.robot.model.createData()


class LinearParametrization:
    """Lifted, base-parameter dynamic regressor and kinematic regressor of a robot.

    Args:
        robot: The nominal robot (known parameters come from it).
        uncertain: Names of the uncertain kinematic parameters, e.g. ``["l11", "l21"]``.
        inertia: ``"rods"`` or ``"general"`` inertial model.
        degree: Polynomial degree of the lifting; found automatically (1..3) if None.
        n_samples: Random states stacked for the base-parameter reduction.
        seed: Seed of the random states used by the checks and the reduction.
        rank_tolerance: Relative singular-value tolerance of the rank decision.
        spread: Relative spread of the lifting's sample lengths around the nominal.

    Raises:
        NameNotFoundError: An uncertain name is not a kinematic parameter.
        ParametrizationError: A parameter does not enter polynomially (dynamics) or
            affinely (kinematics); the message names it and gives the residual.
    """

    def __init__(self, robot, uncertain, inertia: str = "rods", degree: int | None = None, n_samples: int = 40,
                 seed: int = 0, rank_tolerance: float = 1e-9, spread: float = 0.25):
        if inertia not in ("rods", "general"):
            raise InvalidInputError(f'inertia must be "rods" or "general", got {inertia!r}')
        uncertain = [uncertain] if isinstance(uncertain, str) else list(uncertain)
        for name in uncertain:
            if name not in robot.parameters:
                raise NameNotFoundError("parameter", name, robot.parameters, robot.name)
        if len(set(uncertain)) != len(uncertain):
            raise InvalidInputError(f"uncertain parameters are listed twice: {uncertain}")
        if inertia == "rods" and not robot.description.rods:
            raise ParametrizationError(f'robot "{robot.name}" declares no rods; use inertia="general"')
        self.robot = robot
        self.uncertain = tuple(uncertain)
        self.inertia = inertia
        self._rng_seed = seed
        self.nominal_lengths = np.array([robot.parameters[n] for n in self.uncertain])
        self._data = robot.model.createData()
        self.manifold_tolerance = 0.25 * float(np.min(np.abs(self.nominal_lengths))) if uncertain else 1e-6
        self.units = self._inertial_units()
        self.inertial_names = [name for unit in self.units for name in unit.names]
        self._spread = spread
        if degree is None:
            self._build_lifting_auto()
        else:
            self._build_lifting(int(degree))
            residual = self._lifting_residual()
            if residual > 1e-8:
                self._raise_not_polynomial(residual)
        lifting_residual = self._lifting_residual()
        self._enable_affine_kinematics()
        kinematic_residual, offset, nonlinear = self._check_kinematics()
        if nonlinear:
            raise ParametrizationError(
                f"uncertain parameter(s) {', '.join(nonlinear)} do not enter J_T affinely "
                f"(relative residual {kinematic_residual:.2e}); they cannot be adapted by Y7"
            )
        rank, reduction_residual = self._reduce(n_samples, rank_tolerance)
        pruned = self._prune_monomials(n_samples, rank_tolerance)
        if pruned:
            rank, reduction_residual = self._reduce(n_samples, rank_tolerance)
            lifting_residual = max(lifting_residual, self._lifting_residual())
        self.report = ParametrizationReport(
            degree=self.degree, lifting_residual=lifting_residual, n_lifted=len(self.lifted_names), rank=rank,
            rank_tolerance=rank_tolerance, reduction_residual=reduction_residual,
            kinematic_residual=kinematic_residual, kinematic_offset=offset, nonlinear_kinematic=tuple(nonlinear),
            pruned_monomials=tuple(_monomial_name(self.uncertain, e) or "1" for e in pruned),
        )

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

    def _sample_lengths(self, count: int, rng) -> np.ndarray:
        best, best_condition = None, math.inf
        for _ in range(20):
            points = self.nominal_lengths * (1.0 + self._spread * rng.uniform(-1.0, 1.0, (count, len(self.uncertain))))
            V = np.array([_monomials(p, self.exponents) for p in points])
            condition = np.linalg.cond(V)
            if condition < best_condition:
                best, best_condition = points, condition
        return best

    def _build_lifting(self, degree: int, exponents=None) -> None:
        """Sample models, Vandermonde inverse and batch for the given monomials
        (all monomials of degree ≤ ``degree`` if None)."""
        self.degree = degree
        self.exponents = _monomial_exponents(len(self.uncertain), degree) if exponents is None else list(exponents)
        rng = np.random.default_rng(self._rng_seed + 1000 * degree + len(self.exponents))
        points = self._sample_lengths(len(self.exponents), rng)
        V = np.array([_monomials(p, self.exponents) for p in points])
        self._vandermonde_inverse = np.linalg.inv(V)  # coefficients = Vinv @ samples
        self._samples = [_SamplePoint(self.robot, dict(zip(self.uncertain, p, strict=True))) for p in points]
        self._inertia_maps = [self._inertia_map(s.robot) for s in self._samples]
        self._batch = SampleBatch([s.robot for s in self._samples], [s.data for s in self._samples],
                                  None, None)
        # affine fit of J_T over the same samples: J_T(ℓ) = J_0 + Σ ℓ_i J_i
        affine = np.hstack([np.ones((len(points), 1)), points])
        self._affine_pinv = np.linalg.pinv(affine)  # (k+1, K)
        self._batch.affine_pinv = self._affine_pinv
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
        zero = [e for e, norm in zip(self.exponents, norms, strict=True) if norm <= tolerance * norms.max()]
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

    def _enable_affine_kinematics(self) -> None:
        """Use k+1 anchor models for the per-step kinematics when that is exact.

        Checked on fresh random states against the evaluation of every sample model;
        kept off (every sample evaluated) when the lengths move frames in a way that
        is not affine at measured angles.
        """
        rng = np.random.default_rng(self._rng_seed + 5)
        states = self._random_states(2, rng)
        full = [self._batch.evaluate(s.q, s.v) for s in states]
        self._batch.use_affine_kinematics(self._sample_points)
        for state, reference in zip(states, full, strict=True):
            fast = self._batch.evaluate(state.q, state.v)
            for a, b in zip(fast, reference, strict=True):
                if a is not None and np.abs(a - b).max() > 1e-10 * max(1.0, np.abs(b).max()):
                    self._batch.anchors = list(range(self._batch.K))
                    self._batch.mix = None
                    return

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
        rng = np.random.default_rng(self._rng_seed + 3)
        rows = [self.lifted_dynamic_regressor(s.q, s.v, s.w, s.w_dot) for s in self._random_states(n_samples, rng)]
        W = np.vstack(rows)
        norms = np.linalg.norm(W, axis=0)
        self._column_norms = norms
        nonzero = np.flatnonzero(norms > tolerance * norms.max())
        Ws = W[:, nonzero] / norms[nonzero]
        _, R, pivots = scipy.linalg.qr(Ws, mode="economic", pivoting=True)
        diagonal = np.abs(np.diag(R))
        rank = int(np.sum(diagonal > tolerance * diagonal[0] * max(Ws.shape)))
        independent = nonzero[pivots[:rank]]
        dependent = nonzero[pivots[rank:]]
        K = np.linalg.lstsq(W[:, independent], W[:, dependent], rcond=None)[0]  # W_dep = W_ind K
        K[np.abs(K) < 1e-9 * max(1.0, float(np.abs(K).max(initial=0.0)))] = 0.0  # round-off, not relations
        residual = 0.0
        if dependent.size:
            residual = float(np.abs(W[:, independent] @ K - W[:, dependent]).max() / np.abs(W).max())
        order = np.argsort(independent)
        self.base_columns = independent[order]
        n_lifted = W.shape[1]
        B = np.zeros((rank, n_lifted))
        B[np.arange(rank), self.base_columns] = 1.0
        B[:, dependent] = K[order]
        self.base_map = B  # θ1 = B θ_lifted
        # Y1 = Σ_s Y_SL,s G_s: lifting and base selection folded into one matrix per sample
        n_pi = len(self.inertial_names)
        self._base_maps = []
        for s_index, Phi in enumerate(self._inertia_maps):
            G = np.zeros((Phi.shape[0], rank))
            for col, lifted in enumerate(self.base_columns):
                k, p = divmod(int(lifted), n_pi)
                G[:, col] = self._vandermonde_inverse[k, s_index] * Phi[:, p]
            self._base_maps.append(G)
        self._batch.set_base_maps(self._base_maps)
        self.dynamic_parameter_names = [self._base_name(i) for i in range(rank)]
        return rank, residual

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

    # -- sizes and names -----------------------------------------------------------
    @property
    def n_dynamic(self) -> int:
        """Number of base dynamic parameters (length of θ1)."""
        return self.base_map.shape[0]

    @property
    def n_kinematic(self) -> int:
        """Number of kinematic parameters (length of θ7)."""
        return len(self.uncertain)

    @property
    def kinematic_parameter_names(self) -> list[str]:
        return list(self.uncertain)

    def __repr__(self) -> str:
        r = self.report
        return (
            f"LinearParametrization({self.robot.name!r}, uncertain={list(self.uncertain)}, inertia={self.inertia!r}: "
            f"degree {r.degree}, {r.n_lifted} lifted -> {r.rank} base parameters, {self.n_kinematic} kinematic)"
        )

    # -- parameters of a robot ---------------------------------------------------------
    def inertial_parameters(self, robot) -> np.ndarray:
        """``π`` of a robot with the same structure (n_π,)."""
        values = []
        rod_dynamic = {}
        for unit in self.units:
            if unit.kind == "rod":
                values.append(robot.masses[unit.name])
                start, end = robot._blueprint.rod_points(robot.model, unit.rod)
                from .blueprint import rod_inertia

                inertia = rod_inertia(robot.masses[unit.name], start, end)
                rod_dynamic[unit.joint] = rod_dynamic.get(unit.joint, 0.0) + inertia.toDynamicParameters()
        result = []
        k = 0
        for unit in self.units:
            if unit.kind == "rod":
                result.append(np.array([values[k]]))
                k += 1
            else:
                parameters = robot.model.inertias[unit.joint].toDynamicParameters()
                if self.inertia == "rods":
                    parameters = parameters - rod_dynamic.get(unit.joint, 0.0)
                result.append(parameters)
        return np.concatenate(result)

    def lifted_parameters(self, robot) -> np.ndarray:
        """``ℓ^{α_k} π`` of a robot, in the order of ``lifted_names``."""
        self._check_structure(robot)
        lengths = np.array([robot.parameters[n] for n in self.uncertain])
        return np.kron(_monomials(lengths, self.exponents), self.inertial_parameters(robot))

    def dynamic_parameters(self, robot) -> np.ndarray:
        """Base dynamic parameters ``θ1`` of a robot with the same structure (n_dynamic,)."""
        return self.base_map @ self.lifted_parameters(robot)

    def kinematic_parameters(self, robot) -> np.ndarray:
        """Kinematic parameters ``θ7`` (the uncertain lengths) of a robot (n_kinematic,)."""
        self._check_structure(robot)
        return np.array([robot.parameters[n] for n in self.uncertain])

    def _check_structure(self, robot) -> None:
        if robot.description.path != self.robot.description.path or robot.model.nv != self.robot.model.nv:
            raise InvalidInputError(
                f"robot '{robot.name}' ({robot.description.path.name}) does not have the structure of this "
                f"parametrization's robot '{self.robot.name}' ({self.robot.description.path.name})"
            )

    # -- regressors -------------------------------------------------------------------
    def _check_state(self, q, v):
        """Shapes, finiteness, and that q is near the mechanism's manifold.

        The measured q closes the loops of the *true* robot, whose uncertain lengths
        differ from the nominal ones, so the nominal closure residual is not zero;
        it must stay below ``manifold_tolerance`` [m] (default: a quarter of the
        shortest nominal uncertain length).
        """
        robot = self.robot
        q = kin.check_configuration(robot, q)
        v = kin.check_vector(v, robot.nv, "v")
        if robot.closures:
            residual = float(np.max(np.abs(kin.constraint_residual(robot, self._data, q))))
            if residual > self.manifold_tolerance:
                raise InvalidInputError(
                    f"q is off the mechanism: closure residual {residual:.3e} > {self.manifold_tolerance:.3e} "
                    "with the nominal lengths; pass an assembled configuration (robot.forward_kinematics)"
                )
        return q, v

    def evaluate(self, q, v, check: bool = True) -> ParametrizationEvaluation:
        """Everything that depends on the measured state only, computed once.

        One Pinocchio kinematics pass per sample model, then ``P``, ``Ṗ`` and the
        affine task-Jacobian basis ``J_0 + Σ ℓ_i J_i`` with its time variation, for
        all samples at once (:class:`~parallel_adaptive.batched.SampleBatch`). The
        regressors for any (w, ẇ) follow from it without further kinematics.
        ``check=False`` skips the input checks (shapes, finiteness, closure residual)
        for callers that feed assembled states, such as the controllers in a loop.
        """
        if check:
            q, v = self._check_state(q, v)
        P, Pdot, basis, rate_basis = self._batch.evaluate(q, v)
        return ParametrizationEvaluation(q=q, v=v, v_active=v[self.robot.idx_v_active], P=P, Pdot=Pdot,
                                         jacobian_basis=basis, jacobian_rate_basis=rate_basis)

    def evaluate_reference(self, q, v) -> ParametrizationEvaluation:
        """The straightforward path of :meth:`evaluate`: ``closed_loop_state`` and
        separate Jacobian calls for each sample, kept to check the fast one."""
        q, v = self._check_state(q, v)
        va = v[self.robot.idx_v_active]
        Ps, Pdots, jacobians, rates = [], [], [], []
        frame = self.robot.ee_frame_id
        for sample in self._samples:
            state = dyn.closed_loop_state(sample.robot, sample.data, q, va, v=v, check=False)
            Ps.append(state.P)
            Pdots.append(state.Pdot)
            if frame is not None:
                rows = self.robot.task_rows
                Jx = pin.getFrameJacobian(sample.robot.model, sample.data, frame, kin.LWA)[rows]
                dJx = pin.getFrameJacobianTimeVariation(sample.robot.model, sample.data, frame, kin.LWA)[rows]
                jacobians.append(Jx @ state.P)
                rates.append(dJx @ state.P + Jx @ state.Pdot)
        basis = rate_basis = None
        if frame is not None:
            basis = np.tensordot(self._affine_pinv, np.array(jacobians), axes=(1, 0))
            rate_basis = np.tensordot(self._affine_pinv, np.array(rates), axes=(1, 0))
        return ParametrizationEvaluation(q=q, v=v, v_active=va, P=np.array(Ps), Pdot=np.array(Pdots),
                                         jacobian_basis=basis, jacobian_rate_basis=rate_basis)

    def _sample_regressors(self, evaluation, w, w_dot):
        """``P_sᵀ Y_SL,s`` of each sample (straightforward path)."""
        w = kin.check_vector(w, self.robot.n_active, "w")
        w_dot = kin.check_vector(w_dot, self.robot.n_active, "w_dot")
        for s, sample in enumerate(self._samples):
            state = dyn.ClosedLoopState(q=evaluation.q, v=evaluation.v, v_active=evaluation.v_active,
                                        P=evaluation.P[s], Pdot=evaluation.Pdot[s], sigma_min=float("nan"))
            yield closed_loop_slotine_li(sample.robot, sample.data, state, w, w_dot)

    def lifted_dynamic_regressor(self, q, v, w, w_dot, evaluation=None) -> np.ndarray:
        """Lifted regressor (n_active, n_lifted) at the measured state."""
        evaluation = evaluation or self.evaluate(q, v)
        samples = [Y @ Phi for Y, Phi in zip(self._sample_regressors(evaluation, w, w_dot), self._inertia_maps,
                                                strict=True)]
        coefficients = np.tensordot(self._vandermonde_inverse, np.array(samples), axes=(1, 0))  # (K, na, nπ)
        return np.concatenate(list(coefficients), axis=1)

    def dynamic_regressor(self, q, v, w, w_dot, evaluation=None, check: bool = True) -> np.ndarray:
        """Base-parameter regressor ``Y1`` (n_active, n_dynamic).

        ``Y1 @ dynamic_parameters(truth) = M1 ẇ + C1 w + G1`` of the true robot at
        its measured state (q, v), for any reference (w, ẇ) (n_active,).
        Pass ``evaluation = self.evaluate(q, v)`` to reuse the state's kinematics.
        """
        evaluation = evaluation or self.evaluate(q, v, check=check)
        if check:
            w = kin.check_vector(w, self.robot.n_active, "w")
            w_dot = kin.check_vector(w_dot, self.robot.n_active, "w_dot")
        return self._batch.regressor(evaluation.q, evaluation.v, evaluation.P, evaluation.Pdot, w, w_dot)

    def task_jacobian_basis(self, q, v=None) -> np.ndarray:
        """``[J_0, J_1, …, J_k]`` (k+1, task_dim, n_active) with ``J_T = J_0 + Σ ℓ_i J_i``."""
        kin._require_end_effector(self.robot)
        q = kin.check_configuration(self.robot, q)
        v = np.zeros(self.robot.nv) if v is None else v
        return self.evaluate(q, v).jacobian_basis

    def kinematic_regressor(self, q, v_active, evaluation=None) -> np.ndarray:
        """``Y7`` (task_dim, n_kinematic) with ``J_T v_a = Y7 θ7 (+ J_0 v_a)``."""
        v_active = kin.check_vector(v_active, self.robot.n_active, "v_active")
        basis = evaluation.jacobian_basis if evaluation is not None else self.task_jacobian_basis(q)
        return np.einsum("imn,n->mi", basis[1:], v_active)

    def task_jacobian(self, q, theta7) -> np.ndarray:
        """The estimated ``Ĵ_T = J_0 + Σ θ7_i J_i`` (task_dim, n_active)."""
        theta7 = kin.check_vector(theta7, self.n_kinematic, "theta7")
        basis = self.task_jacobian_basis(q)
        return basis[0] + np.einsum("i,imn->mn", theta7, basis[1:])
