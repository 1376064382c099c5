"""A parametrization's per-state kinematics, sample model by sample model."""

from __future__ import annotations

import numpy as np

from parallel_adaptive.parametrization import ParametrizationEvaluation

from . import kinematics


def evaluate(par, q, v) -> ParametrizationEvaluation:
    """What ``par.evaluate(q, v)`` gives, from each sample model's own ``P``, ``Ṗ``,
    ``J_T`` and ``J̇_T`` (:mod:`tests.oracles.kinematics`), mixed to the affine basis
    by the parametrization's least-squares map."""
    Ps, Pdots, jacobians, rates = [], [], [], []
    task = par.robot.ee_frame_id is not None
    for sample in par._samples:
        data = sample.robot.model.createData()
        P, Pdot = kinematics.dependency(sample.robot, data, q, v)
        Ps.append(P)
        Pdots.append(Pdot)
        if task:
            J, Jdot = kinematics.task_jacobian(sample.robot, data, q, v)
            jacobians.append(J)
            rates.append(Jdot)
    bases = None
    if task:
        basis = np.tensordot(par._affine_pinv, np.array(jacobians), axes=(1, 0))
        rate_basis = np.tensordot(par._affine_pinv, np.array(rates), axes=(1, 0))
        bases = np.stack([basis, rate_basis], axis=1)
    return ParametrizationEvaluation(q=q, v=v, v_active=v[par.robot.idx_v_active],
                                     dependency=np.concatenate([Ps, Pdots], axis=2), jacobian_bases=bases)
