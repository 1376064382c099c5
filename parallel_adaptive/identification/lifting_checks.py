"""Checks of a lifting at construction, and the fast paths they choose.

:func:`check_kinematics` checks the affine task Jacobian ``J_T = J_0 + Σ ℓ_i J_i``
that ``Y7`` relies on. Three things make the per-step regressor cheaper when they
are exact for a robot and its uncertain lengths; each is decided by a check here,
and the decision (what was tried, what is used, why) goes to the
parametrization's report:

* :func:`choose_kinematics`: the :class:`~parallel_adaptive.identification.sample_batch.KinematicsMode`
  of the sample batch: affine anchors with one shared ``A_p``, affine anchors, or
  every sample evaluated, the first whose evaluation agrees with every sample's;
* :func:`prune_monomials`: a lifting without the monomials whose coefficients vanish;
* :func:`row_wise_lifting`: one Vandermonde system per row of the regressor, over
  the monomials it uses, with fewer sample models.

:func:`what_would_work` completes a refusal with the lengths that could be adapted.

A candidate lifting must pass the check of the first one
(:func:`~parallel_adaptive.identification.lifting.checked_residual`); when it does not, the
lifting before it is kept and the report says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ParametrizationError
from .base_parameters import BaseParameters, split_at_gap
from .lifting import (
    EXACT,
    Lifting,
    LiftingSetup,
    build_lifting,
    checked_residual,
    monomial_name,
    random_states,
    sample_batch,
)
from .sample_batch import SampleBatch
from .sample_batch_modes import EVERY_SAMPLE, Anchors, KinematicsMode

#: Relative difference up to which a fast evaluation agrees with every sample's.
AGREEMENT = 1e-10

#: Relative spread of ``A_p`` and ``Ȧ_p`` across the samples up to which they are shared.
SHARED = 1e-12


@dataclass(frozen=True)
class KinematicCheck:
    """The affine model ``J_T = J_0 + Σ ℓ_i J_i`` against direct evaluations.

    Attributes:
        residual: Worst relative error on random states.
        offset: Largest relative size of ``J_0``.
        nonlinear: Uncertain lengths that do not enter ``J_T`` affinely.
    """

    residual: float
    offset: float
    nonlinear: tuple[str, ...]
    without_effect: tuple[str, ...] = ()


def check_kinematics(setup: LiftingSetup, batch: SampleBatch) -> KinematicCheck:
    """The affine ``J_T`` of ``batch`` against the task Jacobians of robots with random lengths.

    When it misses, each length changed alone finds the culprits. A length whose
    coefficient in ``J_T`` is zero at every state tried is ``without_effect``: ``Y7``
    has nothing to adapt it from.

    Raises:
        ParallelAdaptiveError: The robot has no end-effector.
    """
    robot, uncertain = setup.robot, setup.uncertain
    robot.require_end_effector()
    rng = np.random.default_rng(setup.seed + 2)
    worst, offset = 0.0, 0.0
    nonlinear = []
    effect = np.zeros(len(uncertain))  # the largest |∂J_T/∂ℓ_i| relative to |J_T|
    for state in random_states(robot, uncertain, 4, rng):
        basis = batch.evaluate(state.q, np.zeros(robot.nv))[1][:, 0]
        J = setup.variant(state.lengths).task_jacobian(state.q)
        predicted = basis[0] + np.einsum("i,imn->mn", state.lengths, basis[1:])
        scale = max(np.abs(J).max(), 1e-300)
        worst = max(worst, float(np.abs(predicted - J).max() / scale))
        offset = max(offset, float(np.abs(basis[0]).max() / scale))
        if uncertain:
            effect = np.maximum(effect, np.abs(basis[1:]).reshape(len(uncertain), -1).max(axis=1) / scale)
    without_effect = tuple(name for name, size in zip(uncertain, effect, strict=True) if size <= EXACT)
    if worst > EXACT:
        for i, name in enumerate(uncertain):
            state = random_states(robot, uncertain, 1, rng)[0]
            basis = batch.evaluate(state.q, np.zeros(robot.nv))[1][:, 0]
            lengths = setup.nominal_lengths.copy()
            lengths[i] *= 1.07
            J = setup.variant(lengths).task_jacobian(state.q)
            predicted = basis[0] + np.einsum("i,imn->mn", lengths, basis[1:])
            if np.abs(predicted - J).max() > EXACT * max(np.abs(J).max(), 1e-300):
                nonlinear.append(name)
        nonlinear = nonlinear or list(uncertain)
    return KinematicCheck(worst, offset, tuple(nonlinear), without_effect)


def what_would_work(setup: LiftingSetup, refused: tuple[str, ...]) -> str:
    """The sentence of a refusal that lists the robot's lengths that could be adapted instead.

    Each other kinematic parameter is tried alone, with the checks of the
    construction: its lifting must be exact (:func:`~parallel_adaptive.identification.lifting.fit_lifting`)
    and ``J_T`` affine in it (:func:`check_kinematics`). Those that pass and leave
    ``J_T`` unchanged at measured joint values are marked: ``Y7`` has nothing to
    adapt them from.

    Args:
        setup: The refused parametrization's setup.
        refused: The lengths refused, left out of the candidates.
    """
    from .lifting import fit_lifting  # the lifting's fit, beside the checks made here

    robot = setup.robot
    usable = []
    for name in (n for n in robot.parameters if n not in refused):
        single = LiftingSetup(robot, (name,), setup.units, setup.spread, setup.seed)
        try:
            lifting, _ = fit_lifting(single)
            batch = sample_batch(lifting)
            check = check_kinematics(single, batch) if robot.task_dim else None
        except ParametrizationError:
            continue
        if check is not None and check.nonlinear:
            continue
        note = ""
        if check is not None:
            state = random_states(robot, (name,), 1, np.random.default_rng(setup.seed + 11))[0]
            basis = batch.evaluate(state.q, np.zeros(robot.nv))[1][:, 0]
            if np.abs(basis[1]).max() <= EXACT * max(np.abs(basis[0]).max(), 1e-300):
                note = " (J_T does not depend on it at measured joint values: nothing to adapt)"
        usable.append(name + note)
    listed = ", ".join(usable) if usable else "none"
    return (f"lengths of '{robot.name}' that pass both checks alone: {listed}; with no uncertain length "
            "(uncertain=[]) the masses and inertias are still adapted")


@dataclass(frozen=True, eq=False)
class KinematicsChoice:
    """The kinematics mode chosen for a lifting.

    Attributes:
        mode: The mode.
        batch: A batch of the lifting's samples in that mode (kinematics only).
        reason: Why, with the checks' numbers.
    """

    mode: KinematicsMode
    batch: SampleBatch
    reason: str


@dataclass(frozen=True, eq=False)
class LiftingChoice:
    """A candidate lifting and what its check decided.

    Attributes:
        lifting: The candidate if it is used, else None (the lifting before it stays).
        residual: Its :func:`~parallel_adaptive.identification.lifting.checked_residual` (nan if none was built).
        reason: What was tried, what is used, and why.
        left_out: The monomials the candidate leaves out, if it is used.
    """

    lifting: Lifting | None
    residual: float
    reason: str
    left_out: tuple[tuple[int, ...], ...] = ()


def _deviation(fast, reference) -> float:
    """Largest difference of the arrays of two evaluations, relative to max(1, size); nan if any is nan."""
    return float(np.max([np.abs(a - b).max() / max(1.0, np.abs(b).max())
                         for a, b in zip(fast, reference, strict=True) if a is not None], initial=0.0))


def _anchors(setup: LiftingSetup, lifting: Lifting) -> Anchors:
    """The anchors: the nominal lengths and, for each i, the nominal with ``ℓ_i`` changed by the spread.

    A frame that ``ℓ_i`` does not move is fetched once, from the nominal. Each
    anchor works in the data of a sample model (same structure; scratch space
    filled again by the regressor calls after the kinematics): fewer data in cache.
    """
    k = len(setup.uncertain)
    nominal = setup.nominal_lengths
    lengths = np.vstack([nominal, nominal * (1.0 + setup.spread * np.eye(k))])
    robots = tuple(setup.variant(point) for point in lengths)
    return Anchors(tuple(robot.model for robot in robots), tuple(s.data.pin for s in lifting.samples[: k + 1]),
                   lengths, robots)


def choose_kinematics(setup: LiftingSetup, lifting: Lifting) -> KinematicsChoice:
    """The fastest kinematics mode that agrees with every sample's evaluation.

    On two random states: whether ``A_p`` and ``Ȧ_p`` are the same for every sample
    (the lengths do not enter them), then the anchors' evaluation with a shared
    ``A_p`` (if so) and without, against every sample's, to :data:`AGREEMENT`.
    """
    robot = setup.robot
    states = random_states(robot, setup.uncertain, 2, np.random.default_rng(setup.seed + 5))
    every = sample_batch(lifting)
    references = [every.evaluate(s.q, s.v) for s in states]
    spreads = []  # of A_p and Ȧ_p across the samples, relative to max(1, their size)
    for s in states:
        passive = every.closure_rows(s.q, s.v)[..., robot.idx_v_passive]
        scale = max(1.0, float(np.abs(passive).max(initial=0.0)))
        spreads.append(float(np.abs(passive - passive[:, :, :1]).max(initial=0.0)) / scale)
    spread = float(np.max(spreads))
    where = f"on {len(states)} random states"
    if not robot.n_constraints:
        shared, why = False, "no closures, so no A_p to share"
    elif every.ip.size != every.m:
        shared, why = False, "A_p is not square"
    elif spread <= SHARED:
        shared, why = True, f"A_p and its rate do not depend on the uncertain lengths (relative spread {spread:.1e} " \
                            f"across the samples {where})"
    else:
        shared, why = False, f"A_p depends on the uncertain lengths (relative spread {spread:.1e} across the " \
                             f"samples {where})"
    anchors = _anchors(setup, lifting)
    tried = []
    for mode in [KinematicsMode(anchors, shared_passive=True)] * shared + [KinematicsMode(anchors)]:
        batch = sample_batch(lifting, mode)
        deviation = float(np.max([_deviation(batch.evaluate(s.q, s.v), r)
                                  for s, r in zip(states, references, strict=True)]))
        if deviation <= AGREEMENT:
            tried.append(f"'{mode.name}' agrees with every sample to {deviation:.1e}")
            return KinematicsChoice(mode, batch, f"{why}; " + "; ".join(tried))
        tried.append(f"'{mode.name}' differs from every sample by {deviation:.1e} > {AGREEMENT:.0e}")
    return KinematicsChoice(EVERY_SAMPLE, every, f"{why}; " + "; ".join(tried) + ": every sample evaluated")


def _names(setup: LiftingSetup, exponents) -> str:
    return ", ".join(monomial_name(setup.uncertain, e) or "1" for e in exponents)


def prune_monomials(setup: LiftingSetup, lifting: Lifting, base: BaseParameters, tolerance: float) -> LiftingChoice:
    """A lifting without the monomials whose lifted columns are identically zero.

    Their coefficient matrices vanish for every state and length (on the stacked
    random samples of the reduction), so the polynomial has no such term and the
    interpolation needs one sample model fewer per pruned monomial. Not tried when
    fewer samples than the affine Jacobian fit needs would remain.
    """
    norms = base.column_norms.reshape(len(lifting.exponents), -1).max(axis=1)
    relative = norms / max(norms.max(), 1e-300)
    nonzero, gap = split_at_gap(relative, tolerance, "the monomials' coefficient norms")
    zero = [e for e, keep in zip(lifting.exponents, nonzero, strict=True) if not keep]
    kept = [e for e in lifting.exponents if e not in zero]
    if not zero:
        return LiftingChoice(None, float("nan"), f"none pruned: every monomial's coefficients are non-zero "
                                                 f"(the smallest {gap.nonzero:.1e} relative to the largest)")
    vanish = f"the coefficients of {_names(setup, zero)} vanish (up to {gap.zero:.1e} relative to the largest)"
    if len(kept) < len(setup.uncertain) + 1:
        return LiftingChoice(None, float("nan"), f"none pruned: {vanish}, but {len(kept)} monomials would leave "
                                                 f"too few sample models for the affine J_T fit")
    candidate = build_lifting(setup, lifting.degree, kept)
    residual = checked_residual(setup, candidate)
    if residual > EXACT:
        return LiftingChoice(None, residual, f"none pruned: {vanish}, but the lifting without them fails its "
                                             f"check (residual {residual:.1e} > {EXACT:.0e})")
    return LiftingChoice(candidate, residual, f"{vanish}: left out, {len(lifting.samples)} -> "
                                              f"{len(candidate.samples)} sample models (residual {residual:.1e})",
                         tuple(zero))


def row_wise_lifting(setup: LiftingSetup, lifting: Lifting, base: BaseParameters, tolerance: float,
                     enabled: bool = True) -> LiftingChoice:
    """Fewer sample models when each row of the regressor uses few monomials.

    Row i of ``Y1(ℓ) Φ(ℓ)`` is the generalized force along active joint i; its
    polynomial in the lengths often has far fewer terms than the lifting's
    monomials (on the shipped robots with proximal lengths, only ``ℓ_i`` times
    an affine function of ``ℓ``). The supports are read from the stacked random
    samples of the reduction; the candidate has as many sample models as the
    largest support needs and one Vandermonde system per row. Its base parameters
    are the ones found before.
    """
    n = len(lifting.exponents)
    if not enabled:
        return LiftingChoice(None, float("nan"), f"not tried (row_supports=False): one system over all {n} monomials")
    norms = base.monomial_norms
    used, _ = split_at_gap(norms / max(norms.max(), 1e-300), tolerance, "the rows' monomial norms")
    supports = [np.flatnonzero(row) for row in used]
    largest = max(s.size for s in supports)
    count = max(largest, len(setup.uncertain) + 1)
    rows = f"each row uses at most {largest} of the {n} monomials"
    if count >= n:
        return LiftingChoice(None, float("nan"), f"one system over all {n} monomials: {rows}, so one system per row "
                                                 f"would need {count} sample models, no fewer")
    candidate = build_lifting(setup, lifting.degree, lifting.exponents, supports)
    residual = checked_residual(setup, candidate)
    if residual > EXACT:
        return LiftingChoice(None, residual, f"one system over all {n} monomials: {rows}, but the row-wise lifting "
                                             f"fails its check (residual {residual:.1e} > {EXACT:.0e})")
    return LiftingChoice(candidate, residual, f"one system per row: {rows}, {count} sample models instead of "
                                              f"{len(lifting.samples)} (residual {residual:.1e})")
