"""A parametrization's per-state kinematics, sample model by sample model."""

from __future__ import annotations

import numpy as np

from parallel_adaptive.identification.parametrization import LinearParametrization, ParametrizationEvaluation

from . import kinematics


def evaluate(par, q, v) -> ParametrizationEvaluation:
    """What ``par.evaluate(q, v)`` gives, from each sample model's own ``P``, ``Ṗ``,
    ``J_T`` and ``J̇_T`` (:mod:`tests.oracles.kinematics`), mixed to the affine basis
    by the least-squares fit over the sample lengths."""
    Ps, Pdots, jacobians, rates = [], [], [], []
    task = par.robot.ee_frame_id is not None
    for sample in par.lifting.samples:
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
        points = par.lifting.points
        affine_pinv = np.linalg.pinv(np.hstack([np.ones((len(points), 1)), points]))  # J_T = J_0 + Σ ℓ_i J_i
        basis = np.tensordot(affine_pinv, np.array(jacobians), axes=(1, 0))
        rate_basis = np.tensordot(affine_pinv, np.array(rates), axes=(1, 0))
        bases = np.stack([basis, rate_basis], axis=1)
    return ParametrizationEvaluation(q=q, v=v, v_active=v[par.robot.idx_v_active],
                                     dependency=np.concatenate([Ps, Pdots], axis=2), jacobian_bases=bases)


class BatchedPython(LinearParametrization):
    """A parametrization whose per-step calls are the Python SampleBatch's, not the compiled kernel's.

    ``evaluate`` and ``dynamic_regressor`` are those of the package before the compiled
    path (identification/sample_batch.py, with its anchors and shared ``A_p``); a
    controller built on it with ``compiled = False`` runs the whole Python per-step
    code: the oracle of the compiled step, and the path it is timed against.
    """

    def __init__(self, parametrization):  # the parametrization's state, shared; no construction again
        self.__dict__.update(parametrization.__dict__)
        self._parametrization = parametrization

    def evaluate(self, q, v, check: bool = True) -> ParametrizationEvaluation:
        dependency, bases = self._batch.evaluate(q, v)
        return ParametrizationEvaluation(q, v, v[self.robot.idx_v_active], dependency, bases)

    def dynamic_regressor(self, q, v, w, w_dot, evaluation=None, check: bool = True):
        evaluation = evaluation or self.evaluate(q, v)
        Y = self._batch.regressor(evaluation.q, evaluation.v, evaluation.dependency, w, w_dot)
        return Y if self.adapted_map is None else Y.dot(self.adapted_map)
