"""Construction checks of a robot: its default configuration, idle motions, mobility and task.

:class:`~parallel_adaptive.kinematics.robot.ParallelRobot` runs
:func:`check_assembly` when it is built: the default configuration is assembled
(:func:`assemble_default`, from :func:`initial_guess`), the idle motions are found
and locked (:mod:`parallel_adaptive.kinematics.idle`), the mobility is checked
(:mod:`parallel_adaptive.kinematics.mobility`), and so are the task's angles
(:func:`check_task_angles`). Each failure names its cause: a missing or superfluous
actuator (and the joints concerned), loops that do not close
(:func:`unclosed_loops_error`), a singular guess. The functions take the robot (a
``ParallelRobot``: a closed-loop model with its description) and a data of it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..exceptions import (
    ConvergenceError,
    DescriptionError,
    MobilityError,
    NameNotFoundError,
    SingularityError,
    outside_stacklevel,
)
from ..model.closed_loop import ClosedLoopData, ClosedLoopModel
from . import assembly, idle
from . import state as ks
from .mobility import check_mobility, constraint_rank, generic_configuration


def check_assembly(robot: ClosedLoopModel, data: ClosedLoopData, find_idle: bool,
               lock: Callable[[np.ndarray], ClosedLoopData]) -> np.ndarray:
    """Assemble the default configuration, lock the idle motions and check the mobility there.

    Args:
        robot: The robot being built.
        data: Its data.
        find_idle: Find the idle motions and lock them (the robot has closures and
            no locks yet).
        lock: ``lock(indices)`` holds those velocity coordinates still and returns
            the robot's new data.

    Returns:
        The default configuration (nq,).

    Raises:
        MobilityError: The mobility does not match the actuators.
        ConvergenceError: The default configuration does not assemble from the
            sidecar's initial guess.
        SingularityError: It assembles at a parallel singularity.
    """
    data = _lock_dangling(robot, data, find_idle, lock)
    try:
        guess, q0 = assemble_default(robot, data, check_singularity=not find_idle, least_squares=find_idle)
    except (ConvergenceError, SingularityError) as error:
        cause = _cause_of(robot, data, error, find_idle)
        if cause is error:  # the guess is to blame: the error itself, with a hint
            raise
        raise cause from error
    if find_idle:
        data, q0 = _lock_idle(robot, data, guess, q0, lock)
        ks.compute_positions(robot, data, q0, check=True)  # raises at a singularity
    check_mobility(robot, data, q0)
    check_task_angles(robot, data, q0)
    return q0


def _lock_dangling(robot: ClosedLoopModel, data: ClosedLoopData, find_idle: bool,
                   lock: Callable[[np.ndarray], ClosedLoopData]) -> ClosedLoopData:
    """Refuse the passive joints that carry no closure frame and no end-effector, or lock them (lenient)."""
    dangling = idle.dangling_joints(robot) if find_idle else []  # else the mobility check names them
    if not dangling:
        return data
    if robot.description.lenient:
        warnings.warn(
            f"{robot.description.path.name}: passive joint(s) {', '.join(dangling)} carry no closure frame and "
            "no end-effector, so nothing determines them; they are locked at their initial values (the "
            "example-parallel-robots loader leaves them free)", UserWarning, stacklevel=outside_stacklevel(),
        )
        return lock(np.concatenate([robot.idx_v_locked, idle.velocity_indices(robot.model, dangling)]))
    raise DescriptionError(
        robot.description.path,
        f"passive joint(s) {', '.join(dangling)} carry no closure frame and no end-effector, so nothing "
        f"determines them; actuate them, lock them (joints: {{{dangling[0]}: fixed}}) or close a loop "
        "through them", "actuated",
    )


def _cause_of(robot: ClosedLoopModel, data: ClosedLoopData, error: Exception, find_idle: bool) -> Exception:
    """Why the default configuration does not assemble: the actuation, open loops, or the guess.

    Too many or too few actuators make the assembly fail first, so the mobility is
    decided at generic assembled configurations before the guess is blamed.
    """
    rank, q_generic = generic_configuration(robot, data, initial_guess(robot))
    if q_generic is None and isinstance(error, ConvergenceError):
        return unclosed_loops_error(robot, data, error)
    mobility = robot.model.nv - rank
    held = robot.n_active + robot.idx_v_locked.size
    if find_idle and q_generic is not None:  # the idle motions there need no actuator either
        split = idle.split_motions(robot, data, q_generic)
        if split.free.shape[1]:
            return MobilityError(mobility, robot.n_active, robot.model.nv, rank, split.idle.shape[1],
                                 idle.moving_joints(robot.model, split.free), split.free.shape[1])
        held += split.idle.shape[1]
        if mobility < held:
            A = ks.compute_constraint_jacobian(robot, data, q_generic)
            return MobilityError(mobility, robot.n_active, robot.model.nv, rank, split.idle.shape[1],
                                 coupled=idle.coupled_actuators(robot, A), redundant=idle.redundant_choice(robot, A))
    if mobility != held:
        return MobilityError(mobility, robot.n_active, robot.model.nv, rank)
    description = robot.description
    if description.initial_guess:
        where, remedy = f"from the initial_guess of {description.path.name}", "change initial_guess"
    else:
        nearest = ", nor as the assembly nearest the URDF's zero pose" if description.lenient else ""
        where = f"from the zero pose of its joints{nearest} ({description.path.name} gives no initial_guess)"
        remedy = "give initial_guess"
    error.args = (
        f"{error}; the actuated joints match the mobility ({mobility}), but the default configuration "
        f"does not assemble {where}: {remedy} (away from singular poses such as a leg stretched straight, "
        "nearer an assembly in the mode wanted)",
    )
    return error


def _lock_idle(robot: ClosedLoopModel, data: ClosedLoopData, guess: np.ndarray, q0: np.ndarray,
               lock: Callable[[np.ndarray], ClosedLoopData]) -> tuple[ClosedLoopData, np.ndarray]:
    """Refuse a free motion at ``q0``, lock the idle ones; the robot's data and its default configuration."""
    split = idle.split_motions(robot, data, q0)
    if split.free.shape[1]:
        rank = constraint_rank(robot, data, q0)
        raise MobilityError(robot.model.nv - rank, robot.n_active, robot.model.nv, rank, split.idle.shape[1],
                            idle.moving_joints(robot.model, split.free), split.free.shape[1])
    if split.idle.shape[1]:
        data = lock(np.sort(np.concatenate([robot.idx_v_locked, idle.choose_locked(robot, split.idle)])))
        try:  # the default configuration of copies: locked coordinates at their guess values
            q0 = assembly.forward_kinematics(robot, data, guess[robot.idx_q_active], guess)
        except ConvergenceError:
            pass  # the assembly found (a locked coordinate moved far from its guess) is kept
    return data, q0


def check_task_angles(robot: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> None:
    """Task angles (roll, pitch, yaw) are angles about one fixed world axis: the end-effector turns about it only.

    Their rows are the angular velocity's component about that axis, the time
    integral of which is the angle only when the frame turns about that axis
    alone; otherwise the angles are not the integrals of their rows.

    Raises:
        DescriptionError: The end-effector turns about another axis, or the task
            has two angles.
    """
    angles = [t for t in robot.task_coordinates if t in ("roll", "pitch", "yaw")]
    if not angles:
        return
    if len(angles) > 1:
        raise DescriptionError(
            robot.description.path, f"the task has the angles {', '.join(angles)}: rotations about two axes do "
            "not commute, so the angles are not the integrals of their Jacobian rows; use task: [pose] for a 3-D "
            "orientation (an error on SO(3))", "end_effector.task",
        )
    P, _ = ks.compute_positions(robot, data, q, check=False)
    J = pin.getFrameJacobian(robot.model, data.pin, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)[3:].dot(P)
    axis = "xyz"[("roll", "pitch", "yaw").index(angles[0])]
    others = [i for i in range(3) if "xyz"[i] != axis]
    scale = max(1.0, float(np.abs(J).max(initial=0.0)))
    turning = [f"{'xyz'[i]}" for i in others if np.abs(J[i]).max(initial=0.0) > 1e-9 * scale]
    if turning:
        raise DescriptionError(
            robot.description.path, f"task angle {angles[0]} is the angle about the world's {axis} axis, but "
            f"frame '{robot.model.frames[robot.ee_frame_id].name}' also turns about {' and '.join(turning)} "
            "at the default configuration, so the angle is not the integral of its Jacobian row; "
            "use task: [pose] for a 3-D orientation (an error on SO(3))", "end_effector.task",
        )


def unclosed_loops_error(robot: ClosedLoopModel, data: ClosedLoopData, error: ConvergenceError,
                         ) -> ConvergenceError:
    """The error when no configuration near the guess closes the loops, naming the worst closure.

    When the least-squares fit does close them, the loops are not to blame: the
    error says so, and blames the forward kinematics at the guess's actuation.
    """
    # the least-squares fit of the closures, run long enough to settle: the worst closure is the suspect
    result = assembly.close_loops_newton(robot, data, initial_guess(robot), max_step=0.2,
                                         max_iterations=5 * assembly.FK_MAX_ITERATIONS)
    if result.converged:
        return ConvergenceError(
            f"the least-squares fit of the closures of '{robot.name}' closes its loops from its initial guess "
            f"(closure residual {result.residual:.3g}, every joint moved), though Newton on every joint, from the "
            f"guess and from 8 perturbations of it, does not: the loops are not to blame, the forward kinematics "
            f"at the guess's actuation fails ({error}); check the actuation (the actuated joints and the mobility "
            f"they leave) and initial_guess (nearer an assembly in the mode wanted)",
            result.residual, result.iterations,
        )
    ks.compute_placements(robot, data, result.q)
    residual = ks.closure_residual(robot, data)
    worst, start = None, 0
    for closure in robot.closures:
        size = float(np.abs(residual[start:start + closure.dim]).max(initial=0.0))
        if worst is None or size > worst[1]:
            worst = (closure, size)
        start += closure.dim
    closure, size = worst
    return ConvergenceError(
        f"the loops of '{robot.name}' do not close near its initial guess, whatever the actuation: Newton on "
        f"every joint, from the guess and from 8 perturbations of it, does not close them; the least-squares "
        f"fit leaves a closure residual of {result.residual:.3g}, the largest at closure '{closure.name}' "
        f"({closure.frames[0]} = "
        f"{closure.frames[1]}, {closure.kind}: {size:.3g}); check that closure's frames and type (a weld "
        f"needs the two frames' orientations to meet too), and the joints of its loop ({error})",
        result.residual, result.iterations,
    )


def assemble_default(robot: ClosedLoopModel, data: ClosedLoopData, check_singularity: bool = True,
                 least_squares: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The guess and the default configuration assembled from it.

    The guess is the sidecar's initial guess. Without one, when the actives'
    zero pose does not assemble (CAD exports need not be assembled at zero), it
    is the assembly nearest the neutral configuration, every joint moved.
    """
    guess = initial_guess(robot)
    try:
        return guess, assembly.forward_kinematics(robot, data, guess[robot.idx_q_active], guess,
                                                  check_singularity, least_squares)
    except ConvergenceError:
        assembled = None if robot.description.initial_guess else assembly.close_loops(robot, data, guess)
        if assembled is None:
            raise
    return assembled, assembly.forward_kinematics(robot, data, assembled[robot.idx_q_active], assembled,
                                                  check_singularity, least_squares)


def initial_guess(robot: ClosedLoopModel) -> np.ndarray:
    """The neutral configuration with the sidecar's initial_guess angles set."""
    q = pin.neutral(robot.model)
    for name, angle in robot.description.initial_guess.items():
        if not robot.model.existJointName(name):
            raise NameNotFoundError(
                "joint", name, list(robot.model.names)[1:], f"{robot.description.path.name}, initial_guess"
            )
        joint = robot.model.joints[robot.model.getJointId(name)]
        if joint.nq != 1:
            raise DescriptionError(
                robot.description.path, f'initial_guess sets one angle, but joint "{name}" has nq = {joint.nq}',
                "initial_guess",
            )
        q[joint.idx_q] = angle
    return q
