"""ParallelRobot: a Pinocchio tree, its loop closures, actuation and parameters.

:func:`load_robot` reads a description (:mod:`parallel_adaptive.description.sidecar`),
compiles it to a :class:`~parallel_adaptive.description.blueprint.Blueprint` (URDFs checked by
yourdfpy, one Pinocchio tree; see :mod:`parallel_adaptive.kinematics.loading`), applies a
parameter set and checks the mechanism's mobility (:mod:`parallel_adaptive.kinematics.compilation`,
:mod:`parallel_adaptive.kinematics.mobility`). The kinematics themselves live in
:mod:`parallel_adaptive.kinematics.state` and :mod:`parallel_adaptive.kinematics.assembly`;
the methods here are thin, documented entry points to them.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..description.blueprint import Blueprint
from ..exceptions import ConvergenceError, InvalidInputError, MobilityError
from ..model.closed_loop import ClosedLoopData, ClosedLoopModel
from ..validation import check_configuration, check_placement, check_vector
from . import assembly, construction, idle
from . import state as ks
from .compilation import compile_closure, end_effector_frame, joint_layout
from .loading import ROBOTS_DIR, changed_parameters, find_sidecar, load_blueprint, parameter_values
from .state import ConstraintJacobianSplit, SingularityMargins

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["ROBOTS_DIR", "ConstraintJacobianSplit", "ParallelRobot", "find_sidecar", "load_robot"]


class ParallelRobot(ClosedLoopModel):
    """A closed-chain robot: a Pinocchio tree plus loop closures and actuation.

    Build one with :func:`load_robot`. The object is a
    :class:`~parallel_adaptive.model.closed_loop.ClosedLoopModel`: what is constant about
    the robot, which the functions of :mod:`parallel_adaptive.model.closed_loop` and
    :mod:`parallel_adaptive.dynamics.reduced` take with a data from :meth:`create_data`.
    Its methods are thin wrappers of those functions on an internal data, so one
    robot's methods must not be called from two threads at once; functions called
    with a data per thread may share the robot (see docs/architecture.md).

    The methods that take a configuration ``q`` raise
    :class:`~parallel_adaptive.InvalidInputError` for one of another size, with NaN
    or infinite entries, or whose quaternions are not of unit norm
    (:func:`~parallel_adaptive.validation.check_configuration`; ``pin.normalize``
    puts one back on the manifold).

    Args:
        blueprint: The compiled description.
        lengths: Kinematic parameter values [m], by name (every parameter).
        masses: Link masses [kg], by link name.
        parameter_set: Name of the parameter set the values come from, or ``"custom"``.
        check: Assemble the default configuration and check the mobility (the
            sample models of regressor lifting skip it).
        locked: Velocity indices of the idle motions' locked coordinates. None:
            found by the check (:mod:`parallel_adaptive.kinematics.idle`); copies
            pass their robot's.

    Raises:
        NameNotFoundError: An actuated joint or the end-effector frame does not exist.
        DescriptionError: An actuated joint has more than one coordinate, or a
            closure joins two frames of one branch.
        MobilityError: With ``check``, the mobility does not match the actuators.
        ConvergenceError: With ``check``, the default configuration does not assemble
            from the sidecar's initial guess.
        SingularityError: With ``check``, it assembles at a parallel singularity.

    Attributes:
        name: Robot name.
        description: The sidecar's validated content.
        model: The Pinocchio tree (all legs, closures open).
        actuated_joints: Actuated joint names, in the sidecar's order: the order of the torques.
        redundant_joints: The actuated joints whose motion the closures determine from
            the others (the sidecar's ``redundant``; empty unless redundantly actuated).
        active_joints: The other actuated joints, in the sidecar's order: the independent
            coordinates ``q_a``, ``v_a`` (all the actuated joints unless redundantly actuated).
        n_actuators: Number of actuated joints (``n_active`` plus the redundant ones).
        passive_joints: Non-actuated joint names with degrees of freedom, in Pinocchio order.
        closures: Compiled loop closures.
        task_coordinates: Names of the task coordinates, e.g. ``("x", "y")``, or ``("pose",)``.
        task_dim: Rows of the task Jacobian and of the task error (6 for a pose).
        task_value_dim: Size of the task values in measurements and recordings (7 for a pose:
            translation and quaternion x, y, z, w).
        pose_task: Whether the task is the full pose (values on SE(3)).
        units: Units of the task coordinates and of the actuators (m or rad per task
            coordinate; N and m/s, or N·m and rad/s, per actuator from its joint type).
        parameters: Current kinematic parameter values [m], by name.
        masses: Current link masses [kg], by link name.
        parameter_set: Name of the parameter set applied, or ``"custom"``.
    """

    def __init__(self, blueprint: Blueprint, lengths: dict[str, float], masses: dict[str, float], parameter_set: str,
                 check: bool = True, locked: np.ndarray | None = None) -> None:
        description = blueprint.description
        self._blueprint = blueprint
        self.description = description
        self.name = description.name
        self.parameters = dict(lengths)
        self.masses = dict(masses)
        self.parameter_set = parameter_set
        self.model = blueprint.build(lengths, masses)
        model = self.model
        find_idle = locked is None and bool(description.closures)
        locked = np.zeros(0, dtype=int) if locked is None else np.asarray(locked, dtype=int)
        layout = joint_layout(model, description, locked)
        self.actuated_joints, self.redundant_joints = layout.actuated_joints, layout.redundant_joints
        self.active_joints, self.passive_joints = layout.active_joints, layout.passive_joints
        self.idx_q_active, self.idx_v_active = layout.idx_q_active, layout.idx_v_active
        #: configuration indices of the actuated joints, ordered as ``actuated_joints``
        self.idx_q_actuated = layout.idx_q_actuated
        self.idx_v_passive = layout.idx_v_passive
        self.units = layout.units
        closures = tuple(compile_closure(model, spec, description.path) for spec in description.closures)
        ClosedLoopModel.__init__(self, self.name, model, closures, self.idx_q_active, self.idx_v_active,
                                 self.idx_v_passive, end_effector_frame(model, description), tuple(description.task),
                                 idx_v_locked=locked, idx_v_actuated=layout.idx_v_actuated)
        self._data = self.create_data()
        self.data = self._data.pin  # the pin.Data of the wrappers' data
        self._default_q = None
        if check:
            self._check_assembly(find_idle)

    # -- construction check ----------------------------------------------
    def _check_assembly(self, find_idle: bool) -> None:
        """Assemble the default configuration, lock the idle motions and check the mobility there.

        See :func:`~parallel_adaptive.kinematics.construction.check_assembly`. Its
        mobility and convergence errors carry the notes of the sidecar's reading
        (:meth:`~parallel_adaptive.description.blueprint.Blueprint.annotate`).
        """
        try:
            self._default_q = construction.check_assembly(self, self._data, find_idle, self._lock)
        except (MobilityError, ConvergenceError) as error:
            self._blueprint.annotate(error)
            raise

    def _lock(self, locked: np.ndarray) -> ClosedLoopData:
        """Hold the velocity coordinates ``locked`` still: the model without them as passives; its new data."""
        held = set(locked.tolist())
        passive = [i for i in self.idx_v_passive.tolist() if i not in held]
        ClosedLoopModel.__init__(self, self.name, self.model, self.closures, self.idx_q_active, self.idx_v_active,
                                 np.array(passive, dtype=int), self.ee_frame_id, self.task_coordinates,
                                 idx_v_locked=locked, idx_v_actuated=self.idx_v_actuated)
        self._data = self.create_data()
        self.data = self._data.pin
        return self._data

    @property
    def locked_coordinates(self) -> list[str]:
        """The coordinates held still to lock the idle motions (joint names, ``[k]`` for a joint of several)."""
        return idle.coordinate_names(self.model, self.idx_v_locked)

    # -- sizes ----------------------------------------------------------------
    @property
    def blueprint(self) -> Blueprint:
        """The compiled description the robot's models are built from (read-only)."""
        return self._blueprint

    def with_gravity(self, gravity: ArrayLike) -> ParallelRobot:
        """A copy with another gravity vector (3,) [m/s²] in the world frame."""
        gravity = check_vector(gravity, 3, "gravity")
        robot = self.copy()
        robot.model.gravity = pin.Motion(gravity, np.zeros(3))
        robot._data = robot.create_data()
        robot.data = robot._data.pin
        return robot

    def __getstate__(self) -> dict:
        # the wrappers' data is made again from the copy (its views must see its own pin.Data)
        state = dict(self.__dict__)
        del state["_data"], state["data"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._data = self.create_data()
        self.data = self._data.pin

    @property
    def nq(self) -> int:
        """Size of a configuration ``q`` (at least ``nv``: a continuous joint has two coordinates)."""
        return self.model.nq

    def __repr__(self) -> str:
        return (
            f"ParallelRobot({self.name!r}, parameters={self.parameter_set!r}, active={list(self.active_joints)}, "
            f"nv={self.nv}, closures={[c.name for c in self.closures]}, task={list(self.task_coordinates)})"
        )

    # -- copies ----------------------------------------------------------------
    def variant(self, lengths: dict[str, float]) -> ParallelRobot:
        """A copy with other lengths, for evaluations at a given state only.

        Unlike :meth:`with_parameters` it does not assemble a default configuration
        nor check mobility, so it works for lengths at which the default guess does
        not assemble (the sample points of regressor lifting).
        """
        values = dict(self.parameters)
        values.update(lengths)
        return ParallelRobot(self._blueprint, values, self.masses, "custom", check=False, locked=self.idx_v_locked)

    def copy(self) -> ParallelRobot:
        """An independent robot with the same parameters (its own scratch data)."""
        return ParallelRobot(self._blueprint, self.parameters, self.masses, self.parameter_set,
                             locked=self.idx_v_locked)

    def with_parameter_set(self, name: str | None) -> ParallelRobot:
        """The same robot with another of its sidecar's parameter sets (None: the URDF's values).

        Raises:
            NameNotFoundError: The sidecar has no such set.
        """
        return load_robot(self.description.path, parameters=name)

    def with_parameters(self, lengths: dict[str, float] | None = None, masses: dict[str, float] | None = None,
                        **changes: float) -> ParallelRobot:
        """A copy with some lengths [m] or link masses [kg] changed.

        Args:
            lengths: Kinematic parameter values by name, e.g. ``{"l11": 0.19}``.
            masses: Link masses by link name, e.g. ``{"AB": 0.2}``.
            **changes: Either kind by name: ``robot.with_parameters(l11=0.19, AB=0.2)``.

        Raises:
            NameNotFoundError: A name is neither a kinematic parameter nor a link with a mass.
            InvalidInputError: A value is not a positive finite number.
        """
        new_lengths, new_masses = changed_parameters(self._blueprint, self.name, self.parameters, self.masses,
                                                     lengths, masses, changes)
        return ParallelRobot(self._blueprint, new_lengths, new_masses, "custom", locked=self.idx_v_locked)

    # -- kinematics (see kinematics.state and kinematics.assembly) ------------------
    def default_configuration(self) -> np.ndarray:
        """An assembled configuration in the default assembly mode (Pinocchio order)."""
        if self._default_q is None:
            self._default_q = construction.assemble_default(self, self._data)[1]
        return self._default_q.copy()

    def forward_kinematics(self, q_active: ArrayLike, q_guess: ArrayLike | None = None) -> np.ndarray:
        """Assemble the mechanism: full ``q`` (Pinocchio order) from active coordinates.

        Newton's method on the passive coordinates, started from ``q_guess`` (the
        default configuration if None) so that the assembly mode of the guess is kept.

        Args:
            q_active: Active joint coordinates, ordered as ``active_joints`` [rad or m].
            q_guess: Starting configuration (nq,).

        Raises:
            ConvergenceError: The closure residual did not reach 1e-12.
            SingularityError: The solution is at a parallel singularity.
        """
        q_guess = self.default_configuration() if q_guess is None else q_guess
        return assembly.forward_kinematics(self, self._data, q_active, q_guess)

    def inverse_kinematics(self, x: ArrayLike, q_guess: ArrayLike | None = None) -> np.ndarray:
        """Full ``q`` (nq,) that places the end-effector at task coordinates ``x``.

        Newton on every coordinate, the closures and the task together, started from
        ``q_guess`` so that its assembly mode is kept.

        For a pose task ``x`` is a ``pin.SE3`` and Newton works on the log error
        ``(p − p_d, log3(R R_dᵀ))``.

        Args:
            x: Task coordinates (task_dim,) [m, rad], or a ``pin.SE3`` for a pose task.
            q_guess: Starting configuration (nq,); the default configuration if None.

        Raises:
            InvalidInputError: ``x`` is not a target of the task (see :meth:`check_task_target`),
                or ``q_guess`` is not a configuration (see :func:`~parallel_adaptive.validation.check_configuration`).
            ParallelAdaptiveError: The robot has no end-effector.
            UnreachableTargetError: No assembled configuration reaches ``x`` from the guess.
            SingularityError: The solution is at a parallel singularity.
        """
        q_guess = self.default_configuration() if q_guess is None else q_guess
        self.require_end_effector()
        x = self.check_task_target(x, "x")
        return assembly.inverse_kinematics(self, self._data, x, check_configuration(self, q_guess).copy())

    def check_task_target(self, x: object, name: str = "x") -> np.ndarray | pin.SE3:
        """A task target of this robot: a ``pin.SE3`` for a pose task, else a vector (task_dim,).

        Raises:
            InvalidInputError: A pose task's target that is not a finite ``pin.SE3``
                whose rotation is a rotation matrix (orthonormal, determinant +1; see
                :func:`~parallel_adaptive.validation.check_placement`), or a
                ``pin.SE3`` (or a vector of the wrong size) for a vector task.
        """
        where = f"the {'pose task' if self.pose_task else 'task'} of '{self.name}'"
        if self.pose_task:
            return check_placement(x, name, f"{where} (position and 3-D orientation)")
        if isinstance(x, pin.SE3):
            raise InvalidInputError(
                f"{name} = {x!r} is a pin.SE3 placement, but {where} is the vector "
                f"({', '.join(self.task_coordinates)}); give {self.task_dim} numbers, or declare "
                "'task: [pose]' in the sidecar for a full-pose task"
            )
        return check_vector(x, self.task_dim, name)

    def end_effector(self, q: ArrayLike) -> np.ndarray | pin.SE3:
        """Task values of the end-effector: ``x`` (task_dim,) [m, rad], or its ``pin.SE3`` for a pose task."""
        self.require_end_effector()
        ks.compute_placements(self, self._data, check_configuration(self, q))
        if self.pose_task:
            return ks.task_placement(self, self._data)
        return ks.task_values(self, self._data)

    def end_effector_placement(self, q: ArrayLike) -> pin.SE3:
        """The end-effector frame's placement in the world (a ``pin.SE3``), whatever the task."""
        self.require_end_effector()
        ks.compute_placements(self, self._data, check_configuration(self, q))
        return ks.task_placement(self, self._data)

    def constraint_residual(self, q: ArrayLike) -> np.ndarray:
        """Closure errors (n_constraints,): translations [m] in the world, rotations [rad]."""
        ks.compute_placements(self, self._data, check_configuration(self, q))
        return ks.closure_residual(self, self._data)

    def constraint_jacobian(self, q: ArrayLike) -> np.ndarray:
        """Constraint Jacobian ``A`` (n_constraints, nv), with ``A v = 0`` on the mechanism."""
        return ks.compute_constraint_jacobian(self, self._data, check_configuration(self, q))

    def constraint_jacobian_split(self, q: ArrayLike) -> ConstraintJacobianSplit:
        """``A_d`` (active columns) and ``A_p`` (passive columns) of the constraint Jacobian."""
        A = ks.compute_constraint_jacobian(self, self._data, check_configuration(self, q))
        return ConstraintJacobianSplit(active=A[:, self.idx_v_active], passive=A[:, self.idx_v_passive])

    def dependency_matrix(self, q: ArrayLike) -> np.ndarray:
        """Dependency matrix ``P`` (nv, n_active) with ``v = P v_active`` (paper eq. 2)."""
        return ks.compute_positions(self, self._data, check_configuration(self, q))[0]

    def dependency_matrix_time_variation(self, q: ArrayLike, v_active: ArrayLike, w: ArrayLike) -> np.ndarray:
        """``Ṗ w`` (nv,) along the motion with active velocity ``v_active`` (n_active,), for ``w`` (n_active,)."""
        w = check_vector(w, self.n_active, "w")
        return self._rates(q, v_active)[0].dot(w)

    def task_jacobian(self, q: ArrayLike) -> np.ndarray:
        """Task Jacobian ``J_T`` (task_dim, n_active) with ``ẋ = J_T v_active`` (paper eq. 1).

        Its rows are the task's rows of the end-effector frame's LOCAL_WORLD_ALIGNED
        Jacobian; for a pose task all six: the origin's linear velocity, then the
        angular velocity, both in world axes.
        """
        self.require_end_effector()
        return ks.compute_positions(self, self._data, check_configuration(self, q))[1]

    def task_jacobian_time_variation(self, q: ArrayLike, v_active: ArrayLike) -> np.ndarray:
        """``J̇_T v_active`` (task_dim,): the task acceleration at zero active acceleration."""
        self.require_end_effector()
        return self._rates(q, v_active)[1].dot(check_vector(v_active, self.n_active, "v_active"))

    def singularity_margins(self, q: ArrayLike) -> SingularityMargins:
        """σ_min of ``A_p`` and of ``J_T`` at ``q`` (no error is raised near zero)."""
        return ks.singularity_margins(self, self._data, check_configuration(self, q))

    def velocity(self, q: ArrayLike, v_active: ArrayLike) -> np.ndarray:
        """Full velocity ``v = P v_active`` (nv,) of active velocity ``v_active`` (n_active,)."""
        v_active = check_vector(v_active, self.n_active, "v_active")
        return ks.compute_velocity(self, self._data, check_configuration(self, q), v_active)[0]

    def _rates(self, q: ArrayLike, v_active: ArrayLike) -> tuple[np.ndarray, np.ndarray | None]:
        """``(Ṗ, J̇_T)`` along the motion of active velocity ``v_active`` at q."""
        q = check_configuration(self, q)
        v = self.velocity(q, v_active)
        _, Pdot, _, J_T_dot = ks.compute_state(self, self._data, q, v, check=True)
        return Pdot, J_T_dot


def load_robot(name_or_path: str | Path, parameters: str | None = "actual") -> ParallelRobot:
    """Load a robot from robots/<name>/ or from any sidecar path.

    Args:
        name_or_path: A robot name in robots/ (``"five_bar"``), a sidecar path, or a
            folder holding one sidecar.
        parameters: Name of the parameter set to apply. When the sidecar defines no
            sets, or for ``None``, the URDF's own values are used.

    Returns:
        The robot, assembled and checked for mobility.

    Raises:
        DescriptionError: Files or keys are missing or malformed.
        NameNotFoundError: A joint, frame, link, parameter set or robot is unknown.
        MobilityError: The mobility does not match the actuators.
    """
    blueprint = load_blueprint(find_sidecar(name_or_path).resolve())
    lengths, masses, set_name = parameter_values(blueprint, parameters)
    return ParallelRobot(blueprint, lengths, masses, set_name)
