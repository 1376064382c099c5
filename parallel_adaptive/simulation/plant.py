"""The true mechanism of a simulation: its measurement and its closed-loop forward dynamics.

The plant's state is the active coordinates and velocities ``(q_a, v_a)``; at every
evaluation the passive coordinates are re-solved by Newton's method (warm-started),
so the closures hold to 1e-12 at every step by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .. import native
from .. import validation as kin
from ..dynamics import reduced as dyn
from ..exceptions import ConvergenceError
from ..kinematics import assembly
from ..kinematics import state as ks
from ..kinematics.idle import split_motions
from ..kinematics.robot import ParallelRobot


@dataclass
class Measurement:
    """What a controller measures at a sampling instant.

    Attributes:
        t: Time [s].
        q: Full configuration (nq,), Pinocchio order.
        v: Full velocity (nv,).
        x: End-effector task coordinates (task_dim,), empty without an end-effector.
        x_dot: Their rates (task_dim,).
        extras: Further named values (empty in the plant's measurements).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    extras: dict = field(default_factory=dict)




def idle_motions_carry_nothing(robot: ParallelRobot, q: np.ndarray, tolerance: float = 1e-12) -> bool:
    """Whether the idle motions at ``q`` carry no inertia and no generalized force.

    ``M k = 0``, ``kᵀ g = 0`` and ``kᵀ c(q, v) = 0`` (two random velocities) for every
    idle motion ``k``, relative to the sizes of ``M``, ``g`` and ``c``: a thin rod's
    spin about its axis. Then an armature on the locked coordinates turns
    ``constraintDynamics`` into the locked dynamics (:class:`TreeDynamics`).
    """
    model = robot.model
    idle = split_motions(robot, robot.create_data(), q, hold_locked=False).idle
    if idle.shape[1] != robot.idx_v_locked.size:
        return False
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q)
    checks = [(M @ idle, M), (g @ idle, g)]
    rng = np.random.default_rng(0)
    for _ in range(2):
        bias = pin.rnea(model, data, q, rng.standard_normal(model.nv), np.zeros(model.nv)) - g
        checks.append((bias @ idle, bias))
    return all(np.abs(along).max(initial=0.0) <= tolerance * max(np.abs(whole).max(initial=0.0), 1e-300)
               for along, whole in checks)


class TreeDynamics:
    """Pinocchio's constrained forward dynamics of the tree with the closures.

    ``constraintDynamics`` knows the closures but not the locks of the idle motions.
    With ``lock_armature``, the tree gets that armature on the locked coordinates:
    where the idle motions carry no inertia and no force
    (:func:`idle_motions_carry_nothing`), any admissible acceleration is a locked
    one plus an idle motion ``k`` that changes nothing in Gauss's function but the
    armature's ``½ ε |k_L|²``, so the minimum is the locked dynamics (for any ε > 0;
    without the armature ``M`` is singular along the idle motions).

    Args:
        robot: The mechanism.
        baumgarte: Optional ``(Kp, Kd)`` gains [1/s², 1/s] of Baumgarte stabilisation
            of the closures (none by default: the default plant projects instead).
        lock_armature: Armature [kg m² or kg] on the locked coordinates, or None for none.
    """

    def __init__(self, robot: ParallelRobot, baumgarte: tuple[float, float] | None = None,
                 lock_armature: float | None = None):
        model = robot.model
        if lock_armature is not None and robot.idx_v_locked.size:
            model = pin.Model(model)
            model.armature[robot.idx_v_locked] += lock_armature
        self.model = model
        self.data = model.createData()
        self.idx_v_actuated = robot.idx_v_actuated
        self._tau = np.zeros(model.nv)
        self.models = pin.StdVec_RigidConstraintModel()
        self.datas = pin.StdVec_RigidConstraintData()
        for closure in robot.closures:
            f1, f2 = (model.frames[i] for i in closure.frame_ids)
            kind = pin.ContactType.CONTACT_6D if closure.rotation_rows else pin.ContactType.CONTACT_3D
            constraint = pin.RigidConstraintModel(kind, model, f1.parentJoint, f1.placement, f2.parentJoint,
                                                  f2.placement, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            if baumgarte is not None:
                constraint.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(*baumgarte))
            self.models.append(constraint)
            self.datas.append(constraint.createData())
        # a planar closure written as a 3D contact has a zero row: the proximal
        # iterations (mu > 0) handle the rank deficiency and converge to round-off
        self.settings = pin.ProximalSettings(1e-13, 1e-13, 1e-9, 30)
        self._free = not len(self.models)  # a tree without closures: plain ABA
        if not self._free:
            pin.initConstraintDynamics(model, self.data, self.models, self.datas)

    def torques(self, tau_actuated: np.ndarray) -> np.ndarray:
        """The tree's torques (nv,) [N·m or N], zero on the joints without an actuator.

        Args:
            tau_actuated: Actuator torques (n_actuators,) [N·m or N], ordered as ``robot.actuated_joints``.

        Returns:
            A buffer that the next call overwrites (Pinocchio copies its inputs).
        """
        tau = self._tau
        tau[self.idx_v_actuated] = tau_actuated
        return tau

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The tree's acceleration (nv,) under the closure forces.

        Args:
            q: Configuration of the tree (nq,).
            v: Its velocity (nv,).
            tau: The tree's torques (nv,) [N·m or N], see :meth:`torques`.
        """
        if self._free:
            return pin.aba(self.model, self.data, q, v, tau)
        return pin.constraintDynamics(self.model, self.data, q, v, tau, self.models, self.datas, self.settings)


class ClosedLoopPlant:
    """The true mechanism: closed-loop forward dynamics and an RK4 step.

    Args:
        robot: The robot that plays the real mechanism (its parameters are the truth).
    """

    def __init__(self, robot: ParallelRobot):
        self.robot = robot
        self.data = robot.create_data()  # assembly, projection, reduced dynamics, energy
        self.measured = robot.create_data()  # the measurement's (its σ_min check and det(A_p) sign)
        #: whether step_projected may take constraintDynamics: no locks, or locks of idle motions
        #: that carry nothing (then with an armature on the locked coordinates, see TreeDynamics)
        self.projected = True
        armature = None
        if robot.idx_v_locked.size:
            q0 = robot.default_configuration()
            self.projected = idle_motions_carry_nothing(robot, q0)
            if self.projected:  # of the size of the tree's inertias, for the conditioning
                diagonal = np.diag(pin.crba(robot.model, robot.model.createData(), q0))
                armature = float(np.mean(diagonal[diagonal > 0.0]))
        self._tree = TreeDynamics(robot, lock_armature=armature)
        #: the compiled RK4 step with projection, on the tree of the accelerations
        self.compiled = native.projected_plant(self._tree.model, robot) if self.projected else None

    def assemble(self, q_active: np.ndarray, q_guess: np.ndarray, check_singularity: bool = True) -> np.ndarray:
        """Full configuration (nq,) for active coordinates (n_active,), warm-started at q_guess (nq,)."""
        return assembly.forward_kinematics(self.robot, self.data, q_active, q_guess, check_singularity)

    def acceleration(self, q: np.ndarray, v_active: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Active acceleration (n_active,) at an assembled configuration q (nq,).

        For the active velocity (n_active,) and the actuator torques (n_actuators,) [N·m or N].
        """
        return dyn.forward_dynamics(self.robot, self.data, q, v_active, tau)

    def _derivative(self, q, v_active, tau, check: bool = False):
        """Active acceleration and the dependency matrix (for the next stage's guess)."""
        state = dyn.closed_loop_state(self.robot, self.data, q, v_active, check=check)
        return dyn.forward_dynamics(self.robot, self.data, q, v_active, tau, state=state), state.P

    def _stage(self, q, P, delta_active):
        """Assemble after moving the actives by delta_active, from a first-order guess."""
        guess = pin.integrate(self.robot.model, q, P @ delta_active)
        return self.assemble(guess[self.robot.idx_q_active], guess, check_singularity=False)

    def step(self, q: np.ndarray, v_active: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of length dt [s] with the actuator torques (n_actuators,) [N·m or N] held constant.

        Each stage's configuration is re-assembled by Newton's method from a
        first-order guess ``q ⊕ P Δq_a``. σ_min(A_p) is checked at the step's start
        (a SingularityError stops the run there).

        Args:
            q: Assembled full configuration (nq,).
            v_active: Active velocity (n_active,).
            tau: Actuator torques (n_actuators,) [N·m or N].
            dt: Step [s].

        Returns:
            The new full configuration (nq,) and active velocity (n_active,).
        """
        k1v = v_active
        k1a, P1 = self._derivative(q, v_active, tau, check=True)
        q2 = self._stage(q, P1, 0.5 * dt * k1v)
        k2v = v_active + 0.5 * dt * k1a
        k2a, P2 = self._derivative(q2, k2v, tau)
        q3 = self._stage(q, P2, 0.5 * dt * k2v)
        k3v = v_active + 0.5 * dt * k2a
        k3a, P3 = self._derivative(q3, k3v, tau)
        q4 = self._stage(q, P3, dt * k3v)
        k4v = v_active + dt * k3a
        k4a, _ = self._derivative(q4, k4v, tau)
        delta = dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        va_new = v_active + dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        q_new = self._stage(q, P3, delta)
        return q_new, va_new

    def step_projected(self, q: np.ndarray, v_active: np.ndarray, tau: np.ndarray, dt: float,
                       v: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step on the tree's (q, v) with the closure forces, then a projection.

        The accelerations are Pinocchio's ``constraintDynamics`` (the tree with the
        closures as bilateral constraints); after the step the passive coordinates
        are re-solved by Newton's method (the closure holds to 1e-12) and the
        velocity is projected, ``v = P v_a``. The same solution as :meth:`step` to
        the integrator's order, at a fraction of the cost; the step runs compiled
        (:mod:`parallel_adaptive.native`). ``constraintDynamics``
        knows the closures but not the locks of idle motions: a robot whose idle
        motions carry no inertia (thin rods spinning) gets an armature on the locked
        coordinates, which makes it the locked dynamics (:class:`TreeDynamics`); any
        other robot with locked idle motions takes :meth:`step` instead.

        Args:
            q: Assembled full configuration (nq,).
            v_active: Active velocity (n_active,).
            tau: Actuator torques (n_actuators,) [N·m or N], held over the step.
            dt: Step [s].
            v: The full velocity (nv,) at q, ``P v_active`` if None.

        Returns:
            The new full configuration (nq,) and active velocity (n_active,).

        Raises:
            ConvergenceError: The passive coordinates cannot be re-solved after the step.
        """
        if not self.projected:
            return self.step(q, v_active, tau, dt)
        if v is None:
            v = ks.compute_positions(self.robot, self.data, kin.check_configuration(self.robot, q))[0] @ v_active
        status, q_new, v_new, iterations, residual = self.compiled.step(q, v, tau, dt)
        if status != native.OK:
            raise assembly.convergence_error(self.robot, residual, iterations, q_new[self.robot.idx_q_active])
        return q_new, v_new

    def step_solve_ivp(self, q: np.ndarray, v_active: np.ndarray, tau: np.ndarray, dt: float,
                       method: str = "DOP853", rtol: float = 1e-10,
                       atol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
        """The same step with scipy's adaptive integrator.

        Args:
            q: Assembled full configuration (nq,).
            v_active: Active velocity (n_active,).
            tau: Actuator torques (n_actuators,) [N·m or N], held over the step.
            dt: Step [s].
            method: The ``scipy.integrate.solve_ivp`` method.
            rtol: Its relative tolerance.
            atol: Its absolute tolerance.

        Returns:
            The new full configuration (nq,) and active velocity (n_active,).

        Raises:
            ConvergenceError: The integrator failed.
        """
        from scipy.integrate import solve_ivp

        n = self.robot.n_active
        guess = [q]

        def rhs(_t, y):
            guess[0] = self.assemble(y[:n], guess[0])
            return np.concatenate([y[n:], self.acceleration(guess[0], y[n:], tau)])

        y0 = np.concatenate([q[self.robot.idx_q_active], v_active])
        solution = solve_ivp(rhs, (0.0, dt), y0, method=method, rtol=rtol, atol=atol)
        if not solution.success:
            raise ConvergenceError(f"solve_ivp failed: {solution.message}", math.nan, 0)
        y = solution.y[:, -1]
        return self.assemble(y[:n], guess[0]), y[n:]

    def measure(self, t: float, q: np.ndarray, v_active: np.ndarray) -> Measurement:
        """Full state and end-effector pose and rate at time t [s] (σ_min(A_p) is checked).

        Args:
            t: Time [s].
            q: Assembled full configuration (nq,); the measurement holds a copy.
            v_active: Active velocity (n_active,).
        """
        robot, data = self.robot, self.measured
        v, x_dot = ks.compute_velocity(robot, data, q, v_active, check=True)
        if x_dot is None:
            return Measurement(t, q.copy(), v, np.zeros(0), np.zeros(0))
        return Measurement(t, q.copy(), v, ks.task_values(robot, data), x_dot)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Total mechanical energy [J] at the configuration (nq,) and full velocity (nv,)."""
        kinetic, potential = dyn.mechanical_energy(self.robot, self.data, q, v)
        return kinetic + potential
