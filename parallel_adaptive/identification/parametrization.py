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
   removed in a fixed column order on stacked random samples (Gautier & Khalil), leaving
   base parameters ``θ_b = B θ_lifted``.
4. The controllers adapt ``θ1 = θ_b`` by default. ``adapted`` names lifted parameters
   to adapt instead (the paper's 14 entries on the five-bar): then ``θ1`` holds those,
   ``θ_b = T θ1`` with ``T`` the columns of ``B`` they name, and ``Y1 = Y_b T``, so
   the gradient law ``dθ1/dt = −Γ Y1ᵀ ρ`` is ``−Γ Tᵀ Y_bᵀ ρ`` (docs/dynamics.md).

``J_T`` is affine in the uncertain lengths at measured angles:
``J_T = J_0 + Σ_i ℓ_i J_i``; ``Y7 = [J_1 v_a … J_k v_a]`` and ``θ7 = ℓ``.

The construction's steps, and the checks that choose its fast paths, are
:mod:`~parallel_adaptive.identification.construction`'s.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from .. import native, validation
from ..exceptions import InvalidInputError
from ..kinematics import state as ks
from .base_parameters import BaseParameters
from .construction import adapted_parameters, check_arguments, construct
from .inertial_model import inertial_parameters, inertial_units
from .lifting import Lifting, LiftingSetup, lifted_regressor, monomials, random_states
from .results import ParametrizationEvaluation, ParametrizationReport

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..kinematics.robot import ParallelRobot


class LinearParametrization:
    """Lifted, base-parameter dynamic regressor and kinematic regressor of a robot.

    Args:
        robot: The nominal robot (known parameters come from it).
        uncertain: Names of the uncertain kinematic parameters, e.g. ``["l11", "l21"]``
            (one name may be given as a string).
        inertia: ``"rods"`` or ``"general"`` inertial model.
        degree: Polynomial degree of the lifting; found automatically (1..3) if None.
        n_samples: Random states stacked for the base-parameter reduction.
        seed: Seed of the random states used by the checks and the reduction.
        rank_tolerance: Relative singular-value tolerance of the rank decision.
        spread: Relative spread of the lifting's sample lengths around the nominal.
        row_supports: Solve one Vandermonde system per row of ``Y1``, over the
            monomials that row uses, with fewer sample models when that is exact
            (checked). False keeps one system over all monomials.
        adapted: Names of lifted parameters (``lifted_names``) that make up ``θ1``,
            instead of the base parameters; every lifted parameter the dynamics
            depend on must be among them. None (the default) adapts the base parameters.

    Raises:
        NameNotFoundError: An uncertain name is not a kinematic parameter, or an
            ``adapted`` name is not a lifted parameter.
        InvalidInputError: ``adapted`` is empty or names a parameter twice.
        ParametrizationError: A parameter does not enter polynomially (dynamics) or
            affinely (kinematics); the message names it, gives the residual and
            lists the robot's lengths that pass both checks alone; or the dynamics
            depend on lifted parameters that ``adapted`` leaves out (the message names them).

    Warns:
        UserWarning: An uncertain length does not change ``J_T`` at measured joint
            values: its kinematic estimate cannot move (``report.kinematic_without_effect``).

    Attributes:
        robot: The nominal robot.
        uncertain: The uncertain lengths' names.
        inertia: The inertial model, ``"rods"`` or ``"general"``.
        units: Its blocks of inertial parameters
            (:class:`~parallel_adaptive.identification.inertial_model.InertialUnit`).
        lifting: The lifting in use (:class:`~parallel_adaptive.identification.lifting.Lifting`).
        base: Its base parameters (:class:`~parallel_adaptive.identification.base_parameters.BaseParameters`).
        adapted: The lifted parameters that make up ``θ1``, or None for the base parameters.
        adapted_map: ``T`` (n_base, n_dynamic) with ``θ_b = T θ1``, or None for the base parameters.
        report: What the checks at construction found, and which fast paths they chose.

    An instance holds Pinocchio ``Data`` and buffers that every evaluation reuses:
    give each thread its own (each campaign run builds its own).
    """

    def __init__(self, robot: ParallelRobot, uncertain: str | Iterable[str], inertia: str = "rods",
                 degree: int | None = None, n_samples: int = 40, seed: int = 0, rank_tolerance: float = 1e-9,
                 spread: float = 0.25, row_supports: bool = True, adapted: Iterable[str] | None = None) -> None:
        self.robot = robot
        self.uncertain = check_arguments(robot, uncertain, inertia)
        self.inertia = inertia
        self.nominal_lengths = np.array([robot.parameters[n] for n in self.uncertain])
        self._data = robot.create_data()
        self.manifold_tolerance = self._manifold_tolerance(seed)
        self.units = inertial_units(robot, inertia)
        construction = construct(LiftingSetup(robot, self.uncertain, self.units, spread, seed), degree, n_samples,
                                 rank_tolerance, row_supports)
        self.lifting: Lifting = construction.lifting
        self.base: BaseParameters = construction.base
        self._batch = construction.batch
        self._kernel = self._evaluated = None
        self.report: ParametrizationReport = construction.report
        self.adapted: tuple[str, ...] | None = None
        self.adapted_map: np.ndarray | None = None
        if adapted is not None:
            self.adapted, self.adapted_map = adapted_parameters(adapted, self.lifted_names, self.base_map,
                                                                robot.name, self.base.rank)

    # -- sizes and names -----------------------------------------------------------
    @property
    def degree(self) -> int:
        """Polynomial degree of the lifting."""
        return self.lifting.degree

    @property
    def exponents(self) -> tuple[tuple[int, ...], ...]:
        """The lifting's monomials ``α_k``, in the lifted order."""
        return self.lifting.exponents

    @property
    def inertial_names(self) -> list[str]:
        """Names of the inertial parameters ``π``."""
        return [name for unit in self.units for name in unit.names]

    @property
    def lifted_names(self) -> tuple[str, ...]:
        """Names of the lifted parameters ``ℓ^α π``."""
        return self.lifting.lifted_names

    @property
    def base_columns(self) -> np.ndarray:
        """The lifted columns kept as base parameters."""
        return self.base.columns

    @property
    def base_map(self) -> np.ndarray:
        """``B`` with ``θ_b = B θ_lifted`` (n_base, n_lifted)."""
        return self.base.base_map

    @property
    def base_parameter_names(self) -> list[str]:
        """Names of the base parameters, e.g. ``m[BC]*l11 + m[CD]*l11``."""
        return list(self.base.names)

    @property
    def n_base(self) -> int:
        """Number of base parameters: the directions of θ1 the dynamics can identify."""
        return self.base.rank

    @property
    def dynamic_parameter_names(self) -> list[str]:
        """Names of the dynamic parameters θ1: the base parameters', or the ``adapted`` ones."""
        return list(self.adapted) if self.adapted is not None else list(self.base.names)

    @property
    def n_dynamic(self) -> int:
        """Number of dynamic parameters (length of θ1): ``n_base``, or the number of ``adapted`` ones."""
        return len(self.adapted) if self.adapted is not None else self.base.rank

    @property
    def n_kinematic(self) -> int:
        """Number of kinematic parameters (length of θ7)."""
        return len(self.uncertain)

    @property
    def kinematic_parameter_names(self) -> list[str]:
        """Names of the kinematic parameters θ7: the uncertain lengths, in order."""
        return list(self.uncertain)

    def __repr__(self) -> str:
        r = self.report
        adapted = "" if self.adapted is None else f", {len(self.adapted)} adapted lifted parameters"
        return (
            f"LinearParametrization({self.robot.name!r}, uncertain={list(self.uncertain)}, inertia={self.inertia!r}: "
            f"degree {r.degree}, {r.sample_models} sample models, {r.n_lifted} lifted -> {r.rank} base parameters"
            f"{adapted}, {self.n_kinematic} kinematic)"
        )

    # -- parameters of a robot ---------------------------------------------------------
    def inertial_parameters(self, robot: ParallelRobot) -> np.ndarray:
        """``π`` of a robot with the same structure (n_π,)."""
        return inertial_parameters(robot, self.units, self.inertia)

    def lifted_parameters(self, robot: ParallelRobot) -> np.ndarray:
        """``ℓ^{α_k} π`` of a robot (n_lifted,), in the order of ``lifted_names``.

        Raises:
            InvalidInputError: The robot does not have this parametrization's structure.
        """
        self._check_structure(robot)
        lengths = np.array([robot.parameters[n] for n in self.uncertain])
        return np.kron(monomials(lengths, self.exponents), self.inertial_parameters(robot))

    def dynamic_parameters(self, robot: ParallelRobot) -> np.ndarray:
        """Dynamic parameters ``θ1`` of a robot with the same structure (n_dynamic,).

        The base parameters ``B θ_lifted``, or with ``adapted`` those lifted parameters.

        Raises:
            InvalidInputError: The robot does not have this parametrization's structure.
        """
        lifted = self.lifted_parameters(robot)
        if self.adapted is None:
            return self.base_map @ lifted
        return lifted[[self.lifted_names.index(name) for name in self.adapted]]

    def base_parameters(self, robot: ParallelRobot) -> np.ndarray:
        """Base parameters ``θ_b = B θ_lifted`` of a robot with the same structure (n_base,).

        Raises:
            InvalidInputError: The robot does not have this parametrization's structure.
        """
        return self.base_map @ self.lifted_parameters(robot)

    def to_base(self, theta1: ArrayLike) -> np.ndarray:
        """The base parameters ``T θ1`` that dynamic parameters (or estimates) stand for (n_base,).

        The part of ``θ1`` the dynamics can identify; ``θ1`` itself (a copy) without ``adapted``.
        Accepts a stack of them (..., n_dynamic) too.
        """
        theta1 = np.array(theta1, dtype=float)
        if theta1.shape[-1:] != (self.n_dynamic,):
            raise InvalidInputError(f"theta1 must have {self.n_dynamic} entries (last axis), got shape {theta1.shape}")
        return theta1 if self.adapted_map is None else theta1 @ self.adapted_map.T

    def kinematic_parameters(self, robot: ParallelRobot) -> np.ndarray:
        """Kinematic parameters ``θ7`` (the uncertain lengths) of a robot (n_kinematic,) [m].

        Raises:
            InvalidInputError: The robot does not have this parametrization's structure.
        """
        self._check_structure(robot)
        return np.array([robot.parameters[n] for n in self.uncertain])

    def _manifold_tolerance(self, seed: int) -> float:
        """How far off its loops (with the nominal lengths) a measured q may be [m or rad].

        A quarter of the shortest nominal uncertain length, or four times the largest
        residual at configurations assembled with the uncertain lengths drawn ±10 %
        around the nominal (the states the construction's own checks use), whichever
        is larger: truths within the lifting's range pass, unassembled q do not.
        """
        if not self.uncertain:
            return 1e-6
        tolerance = 0.25 * float(np.min(np.abs(self.nominal_lengths)))
        if not self.robot.closures:
            return tolerance
        worst = 0.0
        for state in random_states(self.robot, self.uncertain, 4, np.random.default_rng(seed + 13)):
            ks.compute_placements(self.robot, self._data, state.q)
            worst = max(worst, float(np.max(np.abs(ks.closure_residual(self.robot, self._data)))))
        return max(tolerance, 4.0 * worst)

    def _check_structure(self, robot: ParallelRobot) -> None:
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
        it must stay below ``manifold_tolerance`` (:meth:`_manifold_tolerance`).
        """
        robot = self.robot
        q = validation.check_configuration(robot, q)
        v = validation.check_vector(v, robot.nv, "v")
        if robot.closures:
            ks.compute_placements(robot, self._data, q)
            residual = float(np.max(np.abs(ks.closure_residual(robot, self._data))))
            if residual > self.manifold_tolerance:
                raise InvalidInputError(
                    f"q is off the mechanism: closure residual {residual:.3e} > {self.manifold_tolerance:.3e} "
                    "with the nominal lengths; pass an assembled configuration (robot.forward_kinematics)"
                )
        return q, v

    def evaluate(self, q: ArrayLike, v: ArrayLike, check: bool = True) -> ParametrizationEvaluation:
        """Everything that depends on the measured state only, computed once.

        One Pinocchio kinematics pass per sample model, then ``P``, ``Ṗ`` and the
        affine task-Jacobian basis ``J_0 + Σ ℓ_i J_i`` with its time variation, for
        all samples at once (:class:`~parallel_adaptive.identification.sample_batch.SampleBatch`). The
        regressors for any (w, ẇ) follow from it without further kinematics.
        ``check=False`` skips the input checks (shapes, finiteness, closure residual)
        for callers that feed assembled states, such as the controllers in a loop.

        Args:
            q: The measured configuration (nq,).
            v: The measured velocity (nv,).
            check: Check the inputs (see above).

        Raises:
            InvalidInputError: With ``check``, a wrong size, a non-finite value, or a
                ``q`` off the mechanism (closure residual above ``manifold_tolerance``).
        """
        if check:
            q, v = self._check_state(q, v)
        kernel = self._evaluate(q, v)
        batch = self._batch
        dependency = kernel.dependency().reshape(batch.K, batch.nv, 2 * batch.na)
        bases = None if not batch.task_dim else kernel.bases().reshape(-1, 2, batch.task_dim, batch.na)
        evaluation = ParametrizationEvaluation(q, v, v[self.robot.idx_v_active], dependency, bases)
        self._evaluated = (evaluation, kernel.evaluations)
        return evaluation

    @property
    def kernel(self):
        """The compiled lifted regressors (:mod:`parallel_adaptive.native`), made at the first use.

        It holds the sample models' data: a copy of the parametrization makes its own.
        """
        if self._kernel is None:
            self._kernel = native.lifted_kernel([s.robot for s in self.lifting.samples], self._batch.regressor_plan(),
                                                self.adapted_map)
        return self._kernel

    def _evaluate(self, q: np.ndarray, v: np.ndarray):
        """The kernel evaluated at (q, v): every sample's ``P``, ``Ṗ``, ``J_T``, ``J̇_T`` and the basis."""
        kernel = self.kernel
        status = kernel.evaluate(q, v)
        if status != native.OK:
            raise native.sample_failure(self.robot.name, q)
        return kernel

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state["_kernel"] = state["_evaluated"] = None  # compiled objects are rebuilt on use
        return state

    def lifted_dynamic_regressor(self, q: ArrayLike, v: ArrayLike, w: ArrayLike, w_dot: ArrayLike,
                                 evaluation: ParametrizationEvaluation | None = None) -> np.ndarray:
        """Lifted regressor (n_active, n_lifted) at the measured state, by the straightforward path.

        Each sample model's closed-loop regressor, then the Vandermonde systems
        (:func:`~parallel_adaptive.identification.lifting.lifted_regressor`); the
        reference of the per-step :meth:`dynamic_regressor`. ``q`` and ``v`` are not
        read when ``evaluation`` is given.
        """
        evaluation = evaluation or self.evaluate(q, v)
        return lifted_regressor(self.lifting, evaluation.q, evaluation.v, evaluation.dependency, w, w_dot)

    def dynamic_regressor(self, q: ArrayLike, v: ArrayLike, w: ArrayLike, w_dot: ArrayLike,
                          evaluation: ParametrizationEvaluation | None = None, check: bool = True) -> np.ndarray:
        """Regressor ``Y1`` (n_active, n_dynamic) of the dynamic parameters θ1.

        ``Y1 @ dynamic_parameters(truth) = M1 ẇ + C1 w + G1`` of the true robot at
        its measured state (q, v), for any reference (w, ẇ) (n_active,). With
        ``adapted``, ``Y1 = Y_b T`` (``Y_b`` the base-parameter regressor).
        Pass ``evaluation = self.evaluate(q, v)`` to reuse the state's kinematics
        (``q`` and ``v`` are then not read); ``check=False`` skips the checks of the
        state and of (w, ẇ), which must then be float arrays.
        """
        evaluation = evaluation or self.evaluate(q, v, check=check)
        if check:
            w = validation.check_vector(w, self.robot.n_active, "w")
            w_dot = validation.check_vector(w_dot, self.robot.n_active, "w_dot")
        kernel = self.kernel
        if self._evaluated is None or self._evaluated[0] is not evaluation \
                or self._evaluated[1] != kernel.evaluations:  # the kernel holds another state's kinematics
            self._evaluate(evaluation.q, evaluation.v)
            self._evaluated = (evaluation, kernel.evaluations)
        return kernel.regressor(w, w_dot)

    def task_jacobian_basis(self, q: ArrayLike, v: ArrayLike | None = None) -> np.ndarray:
        """``[J_0, J_1, …, J_k]`` (k+1, task_dim, n_active) with ``J_T = J_0 + Σ ℓ_i J_i``.

        ``v`` (nv,) only moves the rates, which are not returned; zero if None.

        Raises:
            ParallelAdaptiveError: The robot has no end-effector.
        """
        self.robot.require_end_effector()
        q = validation.check_configuration(self.robot, q)
        v = np.zeros(self.robot.nv) if v is None else v
        return self.evaluate(q, v).jacobian_basis

    def kinematic_regressor(self, q: ArrayLike, v_active: ArrayLike,
                            evaluation: ParametrizationEvaluation | None = None) -> np.ndarray:
        """``Y7`` (task_dim, n_kinematic) with ``J_T v_a = Y7 θ7 (+ J_0 v_a)``.

        ``q`` is not read when ``evaluation`` is given; ``v_active`` (n_active,) is checked.
        """
        v_active = validation.check_vector(v_active, self.robot.n_active, "v_active")
        basis = evaluation.jacobian_basis if evaluation is not None else self.task_jacobian_basis(q)
        return np.einsum("imn,n->mi", basis[1:], v_active)

    def task_jacobian(self, q: ArrayLike, theta7: ArrayLike) -> np.ndarray:
        """The estimated ``Ĵ_T = J_0 + Σ θ7_i J_i`` (task_dim, n_active)."""
        theta7 = validation.check_vector(theta7, self.n_kinematic, "theta7")
        basis = self.task_jacobian_basis(q)
        return basis[0] + np.einsum("i,imn->mn", theta7, basis[1:])
