"""The compiled per-step path: a C++ extension on Pinocchio's C++ API.

The extension (:mod:`~parallel_adaptive.native.kernels`, built from ``src/`` by ``pip install``) computes, on the
same ``pin.Model`` and the same plan of rows as the Python side
(:class:`~parallel_adaptive.model.closed_loop.ClosedLoopModel`):

* the closed-loop state ``A``, ``Ȧ``, ``P``, ``Ṗ``, ``J_T``, ``J̇_T`` and the σ bound
  of :func:`parallel_adaptive.kinematics.state.compute_state`;
* the closure residual and the damped Newton of
  :func:`parallel_adaptive.kinematics.assembly.solve_passive`;
* the default plant's RK4 step (``constraintDynamics``, then the projection) of
  :meth:`parallel_adaptive.simulation.plant.ClosedLoopPlant.step_projected`;
* the lifted regressors of a :class:`~parallel_adaptive.LinearParametrization`
  (``LiftedKernel``: every sample model's state, the Jacobian basis, ``Y1``);
* the adaptive laws (``AdaptiveLaw``) and the model-based baselines (``ModelLaw``), on
  vector and pose tasks, redundant tasks and redundant actuation
  (:mod:`parallel_adaptive.controllers.compiled`);
* a whole closed-loop run (``ClosedLoopRun``, :mod:`parallel_adaptive.simulation.compiled`).

The model reaches C++ through Pinocchio's serialization (``pin.Model.saveToString``),
so there is one source of truth. Every buffer is allocated once, in the kernel.
``tests/test_native.py`` checks the results against the Python implementations on
every shipped robot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pinocchio as pin  # noqa: F401  (loads libpinocchio_default, which the extension links against)

from ..exceptions import ParallelAdaptiveError

if TYPE_CHECKING:
    from ..model.closed_loop import ClosedLoopModel



def _installed_kernels():
    """The compiled module of the installed distribution, for a source tree imported first.

    ``python -m pytest`` or a script in a checkout puts the checkout's
    ``parallel_adaptive`` (which holds the C++ sources, not the built module) ahead of
    the installed one; the module built by ``pip install .`` of that checkout serves it.
    """
    import importlib.machinery
    import importlib.metadata
    import importlib.util
    import sys

    try:
        files = importlib.metadata.distribution("parallel_adaptive").files or []
    except importlib.metadata.PackageNotFoundError:
        return None
    suffixes = tuple(importlib.machinery.EXTENSION_SUFFIXES)
    for file in files:
        if file.parent.as_posix() == "parallel_adaptive/native" and file.name.startswith("kernels.") \
                and file.name.endswith(suffixes):
            path = file.locate()
            spec = importlib.util.spec_from_file_location(f"{__name__}.kernels", path)
            if spec is None or spec.loader is None:
                return None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            sys.modules[spec.name] = module
            return module
    return None


try:
    from . import kernels
except ImportError as error:  # a source tree imported ahead of the installed package
    kernels = _installed_kernels()
    _IMPORT_ERROR = None if kernels is not None else error
else:
    _IMPORT_ERROR = None

#: Status codes of the kernels (``Status`` in src/closed_loop.hpp).
OK, SINGULAR, NOT_CONVERGED, NOT_FINITE = 0, 1, 2, 3


def sample_failure(robot: str, q) -> Exception:
    """The error of a lifted kernel whose sample models could not be evaluated at ``q``.

    A singular or non-finite ``A_p``: a ``numpy.linalg.LinAlgError``, which ``simulate``
    reports as a divergence.
    """
    import numpy as np

    return np.linalg.LinAlgError(
        f"the closed-loop kinematics of a sample model of '{robot}' failed at q = {q} (a singular or non-finite A_p)"
    )


def extension():
    """The compiled module, or a clear error when the package was not built.

    Raises:
        ParallelAdaptiveError: The extension is missing (a source checkout on the
            path without ``pip install .``).
    """
    if kernels is None:
        raise ParallelAdaptiveError(
            "the compiled part of parallel_adaptive (parallel_adaptive.native.kernels) is missing: install the "
            "package with 'pip install .' (it needs a C++17 compiler) instead of using the source tree "
            f"({_IMPORT_ERROR})"
        )
    return kernels


def closed_loop_kernel(model: ClosedLoopModel):
    """The compiled closed-loop kernel of ``model``: its tree, closures and plan of rows."""
    closures = [(c.frame_ids[0], c.frame_ids[1], list(c.translation_rows), list(c.rotation_rows),
                 -1 if c.axis is None else c.axis) for c in model.closures]
    slots = [(int(row), [int(i) for i in rows], int(s1), int(s2)) for row, rows, s1, s2 in model.rotation_slots]
    return extension().ClosedLoopKernel(
        model.tree.saveToString(), closures, [int(f) for f in model.frames], model.selection,
        [int(f) for f in model.closure_frames], model.closure_selection, int(model.n_translation),
        [int(i) for i in model.translation_order], slots, model.idx_q_active.tolist(), model.idx_v_active.tolist(),
        model.idx_v_passive.tolist(), model.idx_v_actuated.tolist(), int(model.n_constraints), bool(model.square),
        bool(model.has_task), float(model.singularity_tolerance),
    )


def projected_plant(dynamics: pin.Model, model: ClosedLoopModel):
    """The compiled RK4 step with projection: accelerations on ``dynamics``, kinematics of ``model``."""
    return extension().ProjectedPlant(dynamics.saveToString(), closed_loop_kernel(model))


def lifted_kernel(samples: list[ClosedLoopModel], plan: dict, adapted_map=None, closed_form: bool = True):
    """The compiled lifted regressors of a parametrization's sample models.

    Args:
        samples: The sample models (the lifting's robots), one closed-loop kernel each.
        plan: Their batch's :meth:`~parallel_adaptive.identification.sample_batch.SampleBatch.regressor_plan`.
        adapted_map: ``T`` (n_base, n_dynamic), or None for the base parameters.
        closed_form: Whether the anchors whose lengths translate placements alone take
            their differences from the nominal state in closed form (src/closed_loop.hpp,
            ``SharedSlots``); False evaluates their moved frames by their own joint pass.
    """
    import numpy as np

    adapted = np.zeros((0, 0)) if adapted_map is None else np.ascontiguousarray(adapted_map, dtype=float)
    anchors = [closed_loop_kernel(anchor) for anchor in plan.get("anchors", ())]
    empty = np.zeros((0, 0))
    return extension().LiftedKernel(
        [closed_loop_kernel(sample) for sample in samples], plan["basis_map"],
        [model.saveToString() for model in plan["trees"]], plan["kept_q"], plan["kept_v"], plan["used"], plan["G"],
        adapted, anchors, plan.get("mix", empty), plan.get("anchor_basis", empty), plan.get("moved", []),
        closed_form,
    )
