"""The Lyapunov function of the paper along a recorded run, and the parameter errors it weighs.

.. math::

    V = ½|e|² + ½ρᵀM_1ρ + ½β_1|θ̃_1|² + ½β_2|θ̃_7|²

with ``M1`` of the true robot, whose derivative under the adaptive backstepping
law is ``V̇ = −k1|e|² − k2|ρ|²`` (paper Section 3). :func:`lyapunov` evaluates it
from the recorded ``ρ``, task errors and estimates; :func:`parameter_errors` gives
``θ̃1``, ``θ̃7`` at one sample.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import reduced as dyn
from ..exceptions import InvalidInputError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..simulation.results import SimulationResult


def adaptation_weights(result: SimulationResult, beta1: float | None,
                       beta2: float | None) -> tuple[float | None, float | None]:
    """β1, β2 as given, or from the controller settings (β of backstepping, 1/L of the contrast).

    Args:
        result: The recorded run (its ``meta["controller_settings"]``).
        beta1: Weight of θ̃1, or None to read it.
        beta2: Weight of θ̃7, or None to read it.

    Returns:
        The two weights; None for one the settings do not give either.
    """
    settings = result.meta.get("controller_settings") or {}
    if beta1 is None:
        beta1 = settings.get("beta1", 1.0 / settings["ld"] if settings.get("ld") else None)
    if beta2 is None:
        beta2 = settings.get("beta2", 1.0 / settings["lk"] if settings.get("lk") else None)
    return beta1, beta2


def parameter_errors(result: SimulationResult, truth: ParallelRobot, parametrization: LinearParametrization,
                     index: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """θ̂1 − θ1 (n_dynamic,) and θ̂7 − θ7 (n_kinematic,) at one recorded sample.

    Args:
        result: A run that recorded the estimates.
        truth: The robot that played the plant (its parameters are θ1, θ7).
        parametrization: The controller's LinearParametrization.
        index: The sample; the last by default.

    Raises:
        InvalidInputError: The run recorded no estimates, or not as many as the
            parametrization has parameters.
    """
    if result.estimates is None or len(result.estimates) == 0:
        raise InvalidInputError("the run recorded no parameter estimates (not an adaptive controller)")
    theta1 = parametrization.dynamic_parameters(truth)
    theta7 = parametrization.kinematic_parameters(truth)
    if result.estimates.shape[1] != theta1.size + theta7.size:
        raise InvalidInputError(
            f"the run recorded {result.estimates.shape[1]} estimates but the parametrization has "
            f"{theta1.size} dynamic and {theta7.size} kinematic parameters"
        )
    estimate = result.estimates[index]
    return estimate[: theta1.size] - theta1, estimate[theta1.size:] - theta7


def lyapunov(result: SimulationResult, truth: ParallelRobot, parametrization: LinearParametrization,
             beta1: float | None = None, beta2: float | None = None, samples: ArrayLike | None = None) -> np.ndarray:
    """The paper's Lyapunov function along a run, ``V(t)`` (T,) [J-like units].

    ``V = ½|e|² + ½ρᵀM1ρ + ½β1|θ̃1|² + ½β2|θ̃7|²`` (with scale-free gains
    ``½eᵀPe + ½ρᵀM1ρ + ½θ̃1ᵀΓ1⁻¹θ̃1 + ½θ̃7ᵀΓ7⁻¹θ̃7``, ``P`` and the weights read from
    the controller settings) with ``e = x − x_d``, ``ρ`` the
    recorded ``signals["rho"]``, ``M1`` of the true robot at each recorded state and
    ``θ̃ = θ̂ − θ`` from the recorded estimates.

    Args:
        result: A run of an adaptive controller with a reference.
        truth: The robot that played the plant (its parameters are θ1, θ7).
        parametrization: The controller's LinearParametrization.
        beta1: Adaptation weight of θ1; read from the controller settings if None
            (``beta1`` of backstepping, ``1/ld`` of the contrast).
        beta2: Adaptation weight of θ7; likewise (``beta2``, or ``1/lk``).
        samples: Indices of the samples to evaluate (all if None).

    Returns:
        ``V`` at each sample evaluated (T,), or (len(samples),).

    Raises:
        InvalidInputError: The weights are neither given nor in the settings, or
            the run recorded no ``rho``, no reference or no estimates.
    """
    beta1, beta2 = adaptation_weights(result, beta1, beta2)
    if beta1 is None or beta2 is None:
        raise InvalidInputError("give beta1 and beta2: the result's controller settings do not name them")
    if "rho" not in result.signals:
        raise InvalidInputError("the run recorded no signal 'rho' (not an adaptive controller)")
    if result.x_desired is None:
        raise InvalidInputError("the run has no reference, so no task error for V")
    index = np.arange(len(result.t)) if samples is None else np.atleast_1d(np.asarray(samples, dtype=int))
    data = truth.create_data()
    e = result.error
    rho = result.signals["rho"]
    v_active = result.v[:, truth.idx_v_active]
    values = np.empty(index.size)
    settings = result.meta.get("controller_settings") or {}
    P = np.asarray(settings["P"], dtype=float) if "P" in settings else None
    for k, i in enumerate(index):
        M1 = dyn.reduced_dynamics(truth, data, result.q[i], v_active[i]).M1
        error1, error7 = parameter_errors(result, truth, parametrization, i)
        task = e[i] @ e[i] if P is None else e[i] @ P @ e[i]
        values[k] = 0.5 * (task + rho[i] @ M1 @ rho[i] + _weighted(beta1, error1) + _weighted(beta2, error7))
    return values


def _weighted(weight, error: np.ndarray) -> float:
    """``errorᵀ B error`` for a weight B given as a scalar, a diagonal (vector) or a matrix."""
    weight = np.asarray(weight, dtype=float)
    if weight.ndim == 2:
        return float(error @ weight @ error)
    return float(np.sum(weight * error * error))
