"""The mobility of a mechanism: the rank of its constraint Jacobian against its actuators.

The mobility at a configuration is ``nv`` minus the rank of the constraint Jacobian
``A``; a mechanism is driven by its actuators when they are as many as its mobility.
:class:`~parallel_adaptive.kinematics.robot.ParallelRobot` checks it at the default
configuration, and at generic configurations to name the cause when that one does
not assemble.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import MobilityError
from ..model.closed_loop import ClosedLoopData, ClosedLoopModel
from ..validation import check_configuration
from . import assembly
from . import state as ks
from .idle import coupled_actuators, redundant_choice


def constraint_rank(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> int:
    """Rank of ``A`` at ``q``: its singular values above ``1e-9 × max(1, σ_max)``."""
    A = ks.compute_constraint_jacobian(model, data, check_configuration(model, q))
    if not A.shape[0]:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > 1e-9 * max(1.0, s[0])))


def check_mobility(model: ClosedLoopModel, data: ClosedLoopData, q: np.ndarray) -> None:
    """The mobility at ``q`` is the number of actuated joints plus the locked idle motions.

    Raises:
        MobilityError: It is not.
    """
    rank = constraint_rank(model, data, q)
    mobility = model.tree.nv - rank
    locked = model.idx_v_locked.size
    if mobility != model.n_active + locked:
        coupled = coupled_actuators(model, data.A) if mobility < model.n_active + locked else []
        redundant = redundant_choice(model, data.A) if coupled else []
        raise MobilityError(mobility, model.n_active, model.tree.nv, rank, locked, coupled=coupled,
                            redundant=redundant)


def generic_configuration(model: ClosedLoopModel, data: ClosedLoopData, guess: np.ndarray,
                          samples: int = 8) -> tuple[int, np.ndarray | None]:
    """Rank of ``A`` at generic assembled configurations, whatever the actuation, and one of them.

    The rank drops at singular configurations (a leg stretched straight) and is
    largest at generic ones, so this is the largest rank at configurations where
    the loops close, found by Newton on every coordinate from the initial guess
    and from random perturbations of it (±1 per coordinate, fixed seed). When
    none closes, the largest rank at those starting points themselves.

    Args:
        model: The mechanism.
        data: A data of ``model``.
        guess: The initial guess (nq,).
        samples: Number of random perturbations of the guess.

    Returns:
        The rank, and an assembled configuration of that rank (None if none closes).
    """
    rng = np.random.default_rng(0)
    starts = [guess] + [
        pin.integrate(model.tree, guess, rng.uniform(-1.0, 1.0, model.tree.nv)) for _ in range(samples)
    ]
    closed = [q for q in (assembly.close_loops(model, data, q) for q in starts) if q is not None]
    ranks = [constraint_rank(model, data, q) for q in closed or starts]
    best = int(np.argmax(ranks))
    return ranks[best], closed[best] if closed else None
