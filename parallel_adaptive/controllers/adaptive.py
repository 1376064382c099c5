"""Adaptive task-space controllers for uncertain kinematics and dynamics.

* :class:`AdaptiveBackstepping`: Zou & Schueller, eqs. (13)–(26)
  (:mod:`~parallel_adaptive.controllers.backstepping`).
* :class:`AdaptiveJacobian`: Cheah, Liu & Slotine (IJRR 2006), the paper's contrast
  (:mod:`~parallel_adaptive.controllers.adaptive_jacobian`).

What they share, the estimates and the reference motion below, is
:class:`~parallel_adaptive.controllers.adaptive_task.AdaptiveTaskController`.

Both use a :class:`~parallel_adaptive.LinearParametrization`: the estimated Jacobian
``Ĵ_T = J_0 + Σ θ̂7_i J_i``, ``Y7 = [J_i v_a]`` and the base-parameter Slotine–Li
regressor ``Y1``. The reference velocity ``q̇_r = Ĵ_T⁻¹(ẋ_d − α e)`` has the exact
derivative

    q̈_r = Ĵ_T⁻¹ (ẍ_d − α ė − (dĴ_T/dt) q̇_r),
    dĴ_T/dt = J̇_0 + Σ θ̂7_i J̇_i + Σ (dθ̂7_i/dt) J_i,

with ``J̇_i`` the time variations along the measured motion and ``dθ̂7/dt`` the
current adaptation rate, so no past samples are differentiated.

For a pose task (``task: [pose]``) the error is ``e = (p − p_d, log3(R R_dᵀ))``
with ``ė = B ẋ − ν_d`` (:mod:`~parallel_adaptive.kinematics.pose`); every law
above holds with ``Ĵ_T`` replaced by the error Jacobian ``Ĵ_e = B Ĵ_T``, ``Y7`` by
``B Y7``, ``ẋ_d`` by ``ν_d`` and ``ẍ_d`` by ``ν̇_d`` (with ``Ḃ`` in the derivative
of ``Ĵ_e``); ``docs/dynamics.md`` redoes the Lyapunov argument.
"""

from .adaptive_jacobian import AdaptiveJacobian
from .adaptive_task import AdaptiveTaskController
from .backstepping import AdaptiveBackstepping

__all__ = ["AdaptiveBackstepping", "AdaptiveJacobian", "AdaptiveTaskController"]
