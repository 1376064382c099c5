"""What the polarized Slotine–Li regressor misses on joints whose velocity is a twist.

:func:`~parallel_adaptive.dynamics.regressors.polarized_regressor` gives the
symmetric bilinear form of the bias ``c(u) = C(q, u) u``; on a ball, planar or
free-flyer joint, whose velocity coordinates are the components of a twist in the
joint's frame, Pinocchio's Coriolis matrix ``C`` differs from that form by
``M δ`` (:class:`LieGroupCorrection`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["LieGroupCorrection"]


class LieGroupCorrection:
    r"""The part of ``C(q, v) w_r`` that polarization misses on Lie-group joints.

    Polarization gives the symmetric bilinear form ``B(v, w) = ¼ [c(v + w) − c(v − w)]``
    of the bias ``c(u) = C(q, u) u``. In coordinates whose velocity is ``q̇`` that is
    Pinocchio's (Christoffel) ``C(q, v) w``; a joint of constant motion subspace ``S``
    whose velocity is a twist in its own frame (spherical, planar, free-flyer) has
    instead, with the body accelerations ``J a + J̇(v) w`` and Pinocchio's body term
    ``½ [V ×* I W + W ×* I V − I (V × W)]``,

    .. math::

        C(q, v)\,w = B(v, w) + M δ,\qquad δ_k = ½\, Sᵀ (S v_k × S w_k)

    for each such joint ``k`` (``×`` the motion cross product, ``v_k``, ``w_k`` its
    velocity coordinates): the cross terms between a joint and its ancestors cancel
    against ``½ V × W``, the joint's own don't. ``M δ`` is the inertial force of an
    acceleration, so the exact regressor is the polarized one at ``a_r + δ``. For a
    ball joint ``δ_k = ½ ω_v × ω_w``; revolute, prismatic, translation and universal
    joints give zero.

    Args:
        model: The tree whose velocity vectors are corrected.
    """

    def __init__(self, model: pin.Model) -> None:
        angular, planar, free = [], [], []
        for joint in list(model.joints)[1:]:
            kind, start = joint.shortname(), joint.idx_v
            if kind == "JointModelSpherical":
                angular.append(range(start, start + 3))
            elif kind == "JointModelPlanar":
                planar.append(range(start, start + 3))
            elif kind == "JointModelFreeFlyer":
                free.append(range(start, start + 6))
        self.angular = np.array(angular, dtype=int).reshape(-1, 3)
        self.planar = np.array(planar, dtype=int).reshape(-1, 3)
        self.free = np.array(free, dtype=int).reshape(-1, 6)
        self.active = bool(self.angular.size or self.planar.size or self.free.size)

    def __bool__(self) -> bool:
        return self.active

    def delta(self, v: np.ndarray, w_r: np.ndarray) -> np.ndarray:
        """``δ(v, w_r)``, the shape of ``w_r`` (nv,) or (K, nv); ``v`` broadcasts against it."""
        v, w_r = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(w_r, dtype=float))
        delta = np.zeros(w_r.shape)
        if self.angular.size:
            delta[..., self.angular] = 0.5 * np.cross(v[..., self.angular], w_r[..., self.angular])
        if self.planar.size:  # (v_x, v_y, ω_z): the linear part of the motion cross product
            a, b = v[..., self.planar], w_r[..., self.planar]
            delta[..., self.planar[:, 0]] = 0.5 * (b[..., 2] * a[..., 1] - a[..., 2] * b[..., 1])
            delta[..., self.planar[:, 1]] = 0.5 * (a[..., 2] * b[..., 0] - b[..., 2] * a[..., 0])
        if self.free.size:  # (linear, angular) in the joint's frame
            a, b = v[..., self.free], w_r[..., self.free]
            linear = np.cross(a[..., 3:], b[..., :3]) + np.cross(a[..., :3], b[..., 3:])
            delta[..., self.free[:, :3]] = 0.5 * linear
            delta[..., self.free[:, 3:]] = 0.5 * np.cross(a[..., 3:], b[..., 3:])
        return delta

    def corrected(self, v: np.ndarray, w_r: np.ndarray, a_r: np.ndarray) -> np.ndarray:
        """``a_r + δ(v, w_r)``, or ``a_r`` itself when the tree has no such joint."""
        return a_r + self.delta(v, w_r) if self.active else a_r
