"""How a sample batch evaluates the kinematics of its samples: its modes, explicit objects.

A :class:`~parallel_adaptive.identification.sample_batch.SampleBatch` is built with
one :class:`KinematicsMode`: every sample model evaluated (:data:`EVERY_SAMPLE`),
k+1 affine :class:`Anchors` that the samples are mixed from, or anchors with one
shared passive block ``A_p``. The construction of the parametrization decides which
mode is exact for a robot and its uncertain lengths, and reports it
(:mod:`~parallel_adaptive.identification.lifting_checks`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True, eq=False)
class Anchors:
    """k+1 models whose kinematics stand for every sample's.

    Attributes:
        models: The anchors' trees (the structure of the sample models).
        datas: One ``pin.Data`` per anchor (scratch space: it may be a sample
            model's, filled again by the regressor calls after the kinematics).
        lengths: Their uncertain lengths (k+1, k); ``[1 ℓ]`` must be invertible.
        robots: The anchors' closed-loop models, for the compiled kernel (empty if not given).
    """

    models: tuple[pin.Model, ...]
    datas: tuple[pin.Data, ...]
    lengths: np.ndarray
    robots: tuple = ()


@dataclass(frozen=True, eq=False)
class KinematicsMode:
    """How a :class:`SampleBatch` evaluates the kinematics of its samples.

    Attributes:
        anchors: None to evaluate every sample model; else the k+1 anchor models.
            At measured (q, v) the frame Jacobians and their time variations are
            affine in the lengths (the rotations are measured; lengths only move
            joint origins), so ``A``, ``Ȧ`` and the end-effector rows of every
            sample follow from the anchors: ``X_s = [1 ℓ_s] [1 ℓ_anchor]⁻¹ X_anchor``.
        shared_passive: With anchors: ``A_p`` and ``Ȧ_p`` do not depend on the
            lengths, so ``A_p`` is inverted once for all anchors and ``[P | Ṗ]``,
            affine in the lengths as well, is mixed from the anchors'. Needs
            closures with a square ``A_p``.
    """

    anchors: Anchors | None = None
    shared_passive: bool = False

    def __post_init__(self) -> None:
        if self.shared_passive and self.anchors is None:
            raise ValueError("a shared passive block needs anchors")

    @property
    def name(self) -> str:
        """``"every sample"``, ``"affine anchors"`` or ``"affine anchors, shared A_p"``."""
        if self.anchors is None:
            return "every sample"
        return "affine anchors, shared A_p" if self.shared_passive else "affine anchors"


#: Every sample model evaluated: no anchors, no mixing.
EVERY_SAMPLE = KinematicsMode()
