"""The construction of a :class:`~parallel_adaptive.LinearParametrization`, step by step.

:func:`check_arguments` checks the uncertain lengths and the inertial model.
:func:`construct` then, on a :class:`~parallel_adaptive.identification.lifting.LiftingSetup`:

1. fits the lifting of the lowest exact degree (:func:`~parallel_adaptive.identification.lifting.fit_lifting`);
2. chooses how the sample batch evaluates the kinematics and checks that ``J_T`` is
   affine in the lengths (:mod:`~parallel_adaptive.identification.lifting_checks`);
3. reduces the lifted regressor to base parameters
   (:func:`~parallel_adaptive.identification.base_parameters.reduce_to_base`);
4. leaves out the monomials no base parameter uses, and solves one Vandermonde
   system per row of the regressor when that is exact, each choice checked;

and reports what each step found and chose, and why, in a
:class:`~parallel_adaptive.identification.results.ParametrizationReport`. The result
is a :class:`Construction`.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from threadpoolctl import threadpool_limits

from ..exceptions import InvalidInputError, NameNotFoundError, ParametrizationError, outside_stacklevel
from .base_parameters import BaseParameters, base_maps, reduce_to_base
from .lifting import Lifting, LiftingSetup, fit_lifting, monomial_name, sample_batch
from .lifting_checks import (
    KinematicCheck,
    KinematicsChoice,
    LiftingChoice,
    check_kinematics,
    choose_kinematics,
    prune_monomials,
    row_wise_lifting,
    what_would_work,
)
from .results import ParametrizationReport
from .sample_batch import SampleBatch

if TYPE_CHECKING:
    from ..kinematics.robot import ParallelRobot


def check_arguments(robot: ParallelRobot, uncertain: str | Iterable[str], inertia: str) -> tuple[str, ...]:
    """The uncertain names as a tuple, checked against the robot and the inertial model.

    Args:
        robot: The nominal robot.
        uncertain: Names of its uncertain kinematic parameters (one name may be a string).
        inertia: The inertial model, ``"rods"`` or ``"general"``.

    Raises:
        InvalidInputError: An unknown inertial model, or a name listed twice.
        NameNotFoundError: A name is not a kinematic parameter of the robot.
        ParametrizationError: ``"rods"`` for a robot that declares no rods.
    """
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
    return tuple(uncertain)


@dataclass(frozen=True, eq=False)
class Construction:
    """What the construction of a parametrization made.

    Attributes:
        lifting: The lifting in use (:class:`~parallel_adaptive.identification.lifting.Lifting`).
        base: Its base parameters (:class:`~parallel_adaptive.identification.base_parameters.BaseParameters`).
        batch: The sample batch of the per-step evaluation, in the mode chosen, with
            the lifting's and the base's maps.
        report: What the checks found, and which fast paths they chose.
    """

    lifting: Lifting
    base: BaseParameters
    batch: SampleBatch
    report: ParametrizationReport


def construct(setup: LiftingSetup, degree: int | None, n_samples: int, rank_tolerance: float,
              row_supports: bool) -> Construction:
    """Fit, check and reduce the lifting of a setup, and choose its fast paths (module docstring).

    In the main thread its linear algebra runs on one BLAS thread: the systems are
    small (the Delta's relations are a 228 × 114 least-squares problem, 3 ms on one
    thread), and more threads only add their start-up and, when another process holds
    a core, their waits (up to a second for that problem on a busy two-core machine).
    In other threads the limit, which is process-wide, is not touched.

    Args:
        setup: The nominal robot, the uncertain lengths, the inertial model, the spread and the seed.
        degree: Polynomial degree of the lifting; the lowest exact of 1..3 if None.
        n_samples: Random states stacked for the base-parameter reduction.
        rank_tolerance: Relative singular-value tolerance of the rank decision.
        row_supports: Try one Vandermonde system per row of the regressor.

    Raises:
        ParametrizationError: A length does not enter the dynamics polynomially or
            ``J_T`` affinely; the message names it and says what would work.

    Warns:
        UserWarning: An uncertain length does not change ``J_T`` at measured joint values.
    """
    with _one_blas_thread():
        return _construct(setup, degree, n_samples, rank_tolerance, row_supports)


@contextmanager
def _one_blas_thread() -> Iterator[None]:
    """BLAS on one thread for a construction in the main thread; other threads are left alone.

    The limit is process-wide, and a limit set and lifted by overlapping constructions
    in threads (a campaign's thread executor) can leave the process on one thread.
    A process pool's workers construct in their main thread.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _construct(setup: LiftingSetup, degree: int | None, n_samples: int, rank_tolerance: float,
               row_supports: bool) -> Construction:
    try:
        lifting, residual = fit_lifting(setup, degree)
    except ParametrizationError as error:
        refused = getattr(error, "refused", None)
        if refused is None:  # not a refusal of the lengths
            raise
        raise ParametrizationError(f"{error}; {what_would_work(setup, refused)}") from None
    kinematics = choose_kinematics(setup, lifting)
    check = check_kinematics(setup, kinematics.batch)
    if check.nonlinear:
        raise ParametrizationError(
            f"uncertain parameter(s) {', '.join(check.nonlinear)} do not enter J_T affinely "
            f"(relative residual {check.residual:.2e}); they cannot be adapted by Y7; "
            f"{what_would_work(setup, check.nonlinear)}"
        )
    if check.without_effect:
        warnings.warn(
            f"uncertain parameter(s) {', '.join(check.without_effect)} of '{setup.robot.name}' do not change J_T at "
            "measured joint values: Y7 has nothing to adapt them from, and their kinematic estimates will "
            "not move (their effect on the dynamics, if any, is still adapted through Y1); "
            "par.report.kinematic_without_effect lists them", UserWarning, stacklevel=outside_stacklevel(),
        )
    base = reduce_to_base(setup, lifting, kinematics.batch, n_samples, rank_tolerance)
    pruning = prune_monomials(setup, lifting, base, rank_tolerance)
    if pruning.lifting is not None:
        lifting, residual = pruning.lifting, max(residual, pruning.residual)
        kinematics = choose_kinematics(setup, lifting)
        base = reduce_to_base(setup, lifting, kinematics.batch, n_samples, rank_tolerance)
    row_wise = row_wise_lifting(setup, lifting, base, rank_tolerance, enabled=row_supports)
    if row_wise.lifting is not None:
        lifting, residual = row_wise.lifting, max(residual, row_wise.residual)
        kinematics = choose_kinematics(setup, lifting)
    batch = sample_batch(lifting, kinematics.mode, base_maps(lifting, base.columns))
    report = _report(setup, lifting, base, residual, check, rank_tolerance, kinematics, pruning, row_wise)
    return Construction(lifting, base, batch, report)


def _report(setup: LiftingSetup, lifting: Lifting, base: BaseParameters, residual: float, check: KinematicCheck,
            rank_tolerance: float, kinematics: KinematicsChoice, pruning: LiftingChoice,
            row_wise: LiftingChoice) -> ParametrizationReport:
    """The report of a construction: what its checks found, and which fast paths they chose."""

    def name(exponent: tuple[int, ...]) -> str:
        return monomial_name(setup.uncertain, exponent) or "1"

    rows = None if lifting.row_supports is None else tuple(
        tuple(name(lifting.exponents[k]) for k in support) for support in lifting.row_supports)
    return ParametrizationReport(
        degree=lifting.degree, lifting_residual=residual, n_lifted=len(lifting.lifted_names), rank=base.rank,
        rank_tolerance=rank_tolerance, reduction_residual=base.residual, kinematic_residual=check.residual,
        kinematic_offset=check.offset, nonlinear_kinematic=check.nonlinear,
        kinematic_without_effect=check.without_effect,
        pruned_monomials=tuple(name(e) for e in pruning.left_out), sample_models=len(lifting.samples),
        row_monomials=rows, rank_decision=base.rank_decision, kinematics_mode=kinematics.mode.name,
        kinematics_reason=kinematics.reason, pruning_reason=pruning.reason,
        row_supports_reason=row_wise.reason,
    )


def adapted_parameters(adapted: str | Iterable[str], lifted_names: Sequence[str], base_map: np.ndarray,
                       robot_name: str, rank: int) -> tuple[tuple[str, ...], np.ndarray]:
    """The names of ``adapted``, checked, and ``T``: the columns of ``B`` they name.

    ``θ_b = B θ_lifted = T θ1`` holds for every robot when the lifted parameters
    left out have zero columns in ``B`` (the dynamics do not depend on them).

    Raises:
        InvalidInputError: No name, or a name twice.
        NameNotFoundError: A name is not a lifted parameter.
        ParametrizationError: The dynamics depend on a lifted parameter left out.
    """
    names = [adapted] if isinstance(adapted, str) else list(adapted)
    lifted = list(lifted_names)
    if not names:
        raise InvalidInputError(
            "adapted names no parameter; give some of the lifted parameters "
            f"({', '.join(lifted)}), or adapted=None for the base parameters"
        )
    for name in names:
        if name not in lifted:
            raise NameNotFoundError("lifted parameter", str(name), lifted, f"'{robot_name}'")
    if len(set(names)) != len(names):
        twice = sorted({name for name in names if names.count(name) > 1})
        raise InvalidInputError(f"adapted names a lifted parameter twice: {', '.join(twice)}")
    columns = [lifted.index(name) for name in names]
    scale = np.abs(base_map).max(initial=0.0)
    left_out = [name for j, name in enumerate(lifted)
                if j not in columns and np.abs(base_map[:, j]).max(initial=0.0) > 1e-12 * scale]
    if left_out:
        raise ParametrizationError(
            f"the dynamics of '{robot_name}' depend on the lifted parameter(s) {', '.join(left_out)}, which "
            "adapted leaves out, so Y1 T cannot represent them; add them to adapted, or pass adapted=None "
            f"to adapt the {rank} base parameters"
        )
    return tuple(names), base_map[:, columns].copy()
