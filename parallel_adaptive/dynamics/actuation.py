r"""Actuator torques and the generalized forces they exert, for any actuation.

The actuated joints' velocities are ``v_act = W v_a`` with the actuation matrix
``W = S_act P`` (n_actuators, n_active): the rows of the dependency matrix ``P`` at
the actuated joints. Torques ``τ`` on them do the work ``τᵀ v_act = (Wᵀτ)ᵀ v_a``, so
the closed-loop dynamics (:mod:`parallel_adaptive.dynamics.reduced`) see the
generalized force

.. math::

    f = Wᵀ τ.

Without redundant actuation ``W = I`` and ``f = τ``. A redundantly actuated
mechanism (more actuators than independent coordinates, the sidecar's ``redundant``
joints) has a tall ``W``: many torques give one ``f``, and they differ by the
internal forces ``τ ∈ null(Wᵀ)``, which the closures absorb without moving anything.
The controllers design ``f`` and distribute it by minimum norm,

.. math::

    τ = W (WᵀW)^{-1} f,

the smallest torques that exert ``f``: orthogonal to every internal force, so the
actuators never fight each other (docs/redundancy.md).
"""

from __future__ import annotations

import numpy as np

from ..model.closed_loop import ClosedLoopModel


def actuation_matrix(model: ClosedLoopModel, P: np.ndarray) -> np.ndarray:
    """``W = S_act P`` (n_actuators, n_active): the actuated joints' rates per independent rate."""
    return P.take(model.idx_v_actuated, axis=0)


def generalized_forces(model: ClosedLoopModel, P: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``f = Wᵀ τ`` (n_active,) of actuator torques ``tau`` (n_actuators,) [N·m or N]."""
    if not model.redundantly_actuated:
        return tau
    return actuation_matrix(model, P).T.dot(tau)


def minimum_norm_torques(model: ClosedLoopModel, P: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The smallest actuator torques (n_actuators,) with ``Wᵀ τ = force`` (n_active,).

    ``τ = W (WᵀW)⁻¹ f``; ``f`` itself without redundant actuation. ``WᵀW = I + W_rᵀW_r``
    (``W_r`` the redundant actuators' rows) is positive definite, so the solve never fails.
    """
    if not model.redundantly_actuated:
        return force
    W = actuation_matrix(model, P)
    return W.dot(np.linalg.solve(W.T.dot(W), force))
