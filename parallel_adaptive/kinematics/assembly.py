"""Assembly: forward and inverse kinematics, and closing the loops, by one damped Newton.

:func:`damped_newton` is the one solver. Its three uses differ only in what they
solve for:

* :func:`solve_passive` (forward kinematics): the closure residual over the passive
  coordinates, the actives held;
* :func:`inverse_kinematics`: the closure residual and the task error over every
  coordinate;
* :func:`close_loops`: the closure residual over every coordinate (the mobility
  check's assemblies, whatever the actuation).

All work on the manifold (``pin.integrate``), so any joint type works, and limit
each step's largest component so that Newton stays in the basin of its guess (the
assembly mode is kept).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from ..exceptions import ConvergenceError, UnreachableTargetError
from ..linalg import solve
from ..model import closed_loop as cl
from ..validation import check_configuration, check_vector
from . import pose
from . import state as ks

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Closure residual that forward and inverse kinematics must reach.
FK_TOLERANCE = 1e-12
FK_MAX_ITERATIONS = 60


def max_abs(r: np.ndarray) -> float:
    """``max |r_i|`` of a short vector: 0 if empty, NaN if any entry is not finite.

    A Python loop beats ``np.max(np.abs(r))`` at the sizes of closure residuals.
    """
    values = r.tolist()
    return max(map(abs, values), default=0.0) if all(map(math.isfinite, values)) else math.nan


class NewtonResult(NamedTuple):
    """Outcome of :func:`damped_newton`.

    Attributes:
        q: The last configuration (nq,).
        residual: ``max |r|`` there (NaN if it became non-finite).
        iterations: Residual evaluations made.
        converged: Whether ``residual ≤ tolerance``.
    """

    q: np.ndarray
    residual: float
    iterations: int
    converged: bool


def damped_newton(tree: pin.Model, q: np.ndarray, residual: Callable[[np.ndarray], np.ndarray],
                  jacobian: Callable[[np.ndarray], np.ndarray], columns: np.ndarray | None, max_step: float,
                  max_iterations: int = FK_MAX_ITERATIONS, tolerance: float = FK_TOLERANCE,
                  least_squares: bool = False, patience: int | None = None,
                  first: np.ndarray | None = None) -> NewtonResult:
    """Newton's method on the manifold, with steps limited to ``max_step`` per component.

    Args:
        tree: The Pinocchio model whose configurations are iterated.
        q: Starting configuration (nq,); may be modified.
        residual: ``r(q)``; evaluated first at every iterate (a warm start is often solved).
        jacobian: ``∂r/∂(columns of v)`` at the q of the residual just evaluated.
        columns: Velocity indices that move (None: all of them).
        max_step: Largest component of a step [rad or m]; larger steps are scaled down.
        max_iterations: Residual evaluations allowed.
        tolerance: ``max |r|`` to reach.
        least_squares: Always take the least-squares step; else square systems are
            solved by LU (least squares only when singular).
        patience: Stop after this many iterations without a 0.1 % decrease (None: never).
        first: ``r(q)`` at the starting q when the caller has it already.
    """
    best, stalled = math.inf, 0
    value = math.inf
    iteration = 0
    for iteration in range(1, max_iterations + 1):  # noqa: B007 (the count is reported)
        r = residual(q) if first is None or iteration > 1 else first
        value = max_abs(r)
        if value <= tolerance:
            return NewtonResult(q, value, iteration, True)
        if not math.isfinite(value):
            break
        if patience is not None:
            stalled = stalled + 1 if value > 0.999 * best else 0
            best = min(best, value)
            if stalled > patience:
                break
        J = jacobian(q)
        step = solve(J, -r) if not least_squares and J.shape[0] == J.shape[1] else None
        if step is None:
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
        largest = max_abs(step)  # no unknown: empty step
        if largest > max_step:
            step *= max_step / largest
        if columns is not None:
            dv = np.zeros(tree.nv)
            dv[columns] = step
            step = dv
        q = pin.integrate(tree, q, step)
    return NewtonResult(q, value, iteration, False)


def forward_kinematics(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, q_active: ArrayLike,
                       q_guess: ArrayLike, check_singularity: bool = True, least_squares: bool = False) -> np.ndarray:
    """Assemble the mechanism: the full ``q`` (nq,) of active coordinates ``q_active``.

    Newton starts from ``q_guess`` (nq,) with its actives replaced, so that the
    guess's assembly mode is kept (see :func:`solve_passive`). Both are checked.

    Raises:
        InvalidInputError: ``q_active`` or ``q_guess`` has the wrong size or is not finite.
        ConvergenceError: The closure residual did not reach :data:`FK_TOLERANCE`.
        SingularityError: With ``check_singularity``, the solution is parallel-singular.
    """
    q_active = check_vector(q_active, model.n_active, "q_active")
    q = check_configuration(model, q_guess).copy()
    q[model.idx_q_active] = q_active
    return solve_passive(model, data, q, check_singularity, least_squares)


def _passive_functions(model: cl.ClosedLoopModel, data: cl.ClosedLoopData) -> tuple[Callable, Callable]:
    """The closure residual and its Jacobian over the passive velocities, for Newton."""
    tree, pdata, passive = model.tree, data.pin, model.idx_v_passive
    residual_of = ks.closure_residual

    def residual(q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(tree, pdata, q)
        return residual_of(model, data)

    def jacobian(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(tree, pdata, q)  # the frame calls place their frames
        return ks.constraint_rows(model, data).take(passive, axis=1)

    return residual, jacobian


def solve_passive(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, q: np.ndarray,
                  check_singularity: bool = True, least_squares: bool = False) -> np.ndarray:
    """Forward kinematics on a checked ``q`` holding the actives and the passive guess.

    The residual alone is evaluated first and after each step (frame placements);
    Jacobians only when a step is needed. ``q`` may be modified. ``least_squares``
    takes least-squares (minimum-norm) steps, for passive coordinates that the
    closures do not determine (idle motions not yet locked).

    Raises:
        ConvergenceError: The closure residual did not reach :data:`FK_TOLERANCE`.
        SingularityError: With ``check_singularity``, the solution is parallel-singular.
    """
    functions = data.solvers.get("passive")
    if functions is None:  # made once per data: the loop of a simulation calls this every step
        functions = data.solvers["passive"] = _passive_functions(model, data)
    residual, jacobian = functions
    first = residual(q)
    if max_abs(first) <= FK_TOLERANCE:  # assembled already (the plant's step, a warm start): no solver set-up
        if check_singularity:
            ks.compute_positions(model, data, q, check=True)  # raises at a singularity
        return q
    result = damped_newton(model.tree, q, residual, jacobian, model.idx_v_passive, 0.5, first=first,
                           least_squares=least_squares)
    if result.converged:
        if check_singularity:
            ks.compute_positions(model, data, result.q, check=True)  # raises at a singularity
        return result.q
    raise convergence_error(model, result.residual, result.iterations, result.q[model.idx_q_active])


def convergence_error(model: cl.ClosedLoopModel, residual: float, count: int,
                      q_active: np.ndarray) -> ConvergenceError:
    """The error of a forward kinematics that stopped at ``residual`` after ``count`` iterations."""
    where = f"after {count} iteration{'s' * (count != 1)} at q_active = {np.round(q_active, 6).tolist()}"
    if not math.isfinite(residual):
        message = (f"the closure residual became non-finite ({residual}) {where}; "
                   "check that the lengths and placements of the model are finite")
    else:
        message = (f"closure residual {residual:.3e} > {FK_TOLERANCE:.0e} {where}; "
                   "the active coordinates may be outside the workspace, or the guess too far")
    return ConvergenceError(f"forward kinematics of '{model.name}' did not converge: {message}", residual, count)


def inverse_kinematics(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, x: np.ndarray,
                       q: np.ndarray) -> np.ndarray:
    """Newton on every coordinate, closures and task together, from a checked guess ``q``.

    Raises:
        UnreachableTargetError: The residual did not reach :data:`FK_TOLERANCE`.
        SingularityError: The solution is parallel-singular.
    """
    model.require_end_effector()
    tree, pdata, rows = model.tree, data.pin, model.task_rows
    if model.pose_task:
        residual, jacobian = _pose_functions(model, data, x)
    else:
        def residual(q: np.ndarray) -> np.ndarray:
            pin.computeJointJacobians(tree, pdata, q)
            pin.updateFramePlacements(tree, pdata)
            return np.concatenate([ks.closure_residual(model, data),
                                   ks.task_error(model, ks.task_values(model, data), x)])

        def jacobian(_q: np.ndarray) -> np.ndarray:
            frame = pin.getFrameJacobian(tree, pdata, model.ee_frame_id, cl.LWA)[rows]
            return np.vstack([ks.constraint_rows(model, data), frame])

    result = damped_newton(tree, q, residual, jacobian, None, max_step=0.3, max_iterations=2 * FK_MAX_ITERATIONS,
                           least_squares=True, patience=15)
    if result.converged:
        ks.compute_positions(model, data, result.q, check=True)  # raises at a singularity
        return result.q
    count = result.iterations
    if not math.isfinite(result.residual):
        reason = (f": the residual became non-finite ({result.residual}) after {count} iteration"
                  f"{'s' * (count != 1)}; check that the lengths and placements of the model are finite")
    else:
        reason = (f" (residual {result.residual:.3e} > {FK_TOLERANCE:.0e}); it is likely outside the workspace "
                  "of this assembly mode")
    target = _target_text(x)
    raise UnreachableTargetError(
        f"inverse kinematics of '{model.name}': target x = {target} is not reached{reason}",
        result.residual, count,
    )


def _target_text(x) -> str:
    """A target in a message: a vector's rounded entries, or a placement's translation and rotation vector."""
    if isinstance(x, pin.SE3):
        return (f"SE3(translation {np.round(x.translation, 6).tolist()}, rotation vector "
                f"{np.round(pin.log3(x.rotation), 6).tolist()})")
    return str(np.round(x, 6).tolist())


def _pose_functions(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, target: pin.SE3):
    """The closure residual and the pose error ``(p − p_d, log3(R R_dᵀ))``, and their Jacobian.

    The pose error's Jacobian is ``blockdiag(I, J_l⁻¹(e_R))`` times the frame's
    LOCAL_WORLD_ALIGNED Jacobian (:mod:`~parallel_adaptive.kinematics.pose`), so
    Newton's steps are exact to first order on SE(3).
    """
    tree, pdata, frame_id = model.tree, data.pin, model.ee_frame_id
    last = {}

    def residual(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(tree, pdata, q)
        pin.updateFramePlacements(tree, pdata)
        error = pose.placement_error(pdata.oMf[frame_id], target)
        last["error"] = error
        return np.concatenate([ks.closure_residual(model, data), error])

    def jacobian(_q: np.ndarray) -> np.ndarray:
        frame = pin.getFrameJacobian(tree, pdata, frame_id, cl.LWA)
        frame[3:] = pose.log_jacobian(last["error"][3:]).dot(frame[3:])
        return np.vstack([ks.constraint_rows(model, data), frame])

    return residual, jacobian


def close_loops(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, q: np.ndarray) -> np.ndarray | None:
    """A configuration near ``q`` where the loops close to 1e-10, every joint moved.

    None if Newton fails. The mobility check uses it, whatever the actuation.
    """
    result = close_loops_newton(model, data, q)
    return result.q if result.converged else None


def close_loops_newton(model: cl.ClosedLoopModel, data: cl.ClosedLoopData, q: np.ndarray, max_step: float = 0.5,
                       max_iterations: int = FK_MAX_ITERATIONS) -> NewtonResult:
    """Least-squares Newton on every coordinate, closure residual to 1e-10, from ``q``."""
    tree, pdata = model.tree, data.pin

    def residual(q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(tree, pdata, q)
        return ks.closure_residual(model, data)

    def jacobian(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(tree, pdata, q)
        pin.updateFramePlacements(tree, pdata)
        return ks.constraint_rows(model, data)

    return damped_newton(tree, q, residual, jacobian, None, max_step=max_step, max_iterations=max_iterations,
                         tolerance=1e-10, least_squares=True)
