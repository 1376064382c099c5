"""The closed-loop model and its data, in Pinocchio's idiom.

:class:`ClosedLoopModel` holds what is constant about a mechanism: the open tree
(a ``pin.Model``), the closures, the active and passive index maps, the task, and
the plan of which frame Jacobians give which rows. :meth:`ClosedLoopModel.create_data`
makes a :class:`ClosedLoopData` that holds every buffer, the ``pin.Data`` and the
views of its placements. The functions that compute a configuration's closed-loop
state take both and write into the data (:mod:`parallel_adaptive.kinematics.state`).

A data belongs to one thread at a time; models are shared freely. Copies and
pickles of a data are made from its model (:meth:`ClosedLoopData.__reduce__`), so
that their views are views of their own ``pin.Data``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import ParallelAdaptiveError
from .lie_groups import LieGroupCorrection

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Joints on which Pinocchio 4.1's ``computeCoriolisMatrix`` leaves the joint's own bias
#: out: neither ``C v = c`` nor ``Ṁ = C + Cᵀ`` holds there
#: (:func:`parallel_adaptive.dynamics.reduced.coriolis_matrix` polarizes instead).
PINOCCHIO_CORIOLIS_WRONG = frozenset({"JointModelUniversal", "JointModelSphericalZYX"})

#: Task coordinate names and their rows in a frame's 6-D (linear, angular) Jacobian.
TASK_ROWS = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}

#: The task name of a full pose (alone in a task): the frame's placement on SE(3),
#: all six rows of its Jacobian (linear velocity of the origin, then angular velocity).
POSE = "pose"


@dataclass(frozen=True)
class Closure:
    """A compiled loop closure.

    Attributes:
        name: Closure name from the sidecar.
        frames: Names of the two frames.
        frame_ids: Their Pinocchio frame ids.
        translation_rows: World axes (0, 1, 2) whose translation is constrained.
        rotation_rows: Axes of the second frame (0, 1, 2) whose rotation is constrained.
        kind: Closure type from the sidecar.
        axis: Hinge axis (0, 1, 2) of a revolute closure, in the second frame.
    """

    name: str
    frames: tuple[str, str]
    frame_ids: tuple[int, int]
    translation_rows: tuple[int, ...]
    rotation_rows: tuple[int, ...]
    kind: str
    axis: int | None

    @property
    def dim(self) -> int:
        """Number of constrained directions."""
        return len(self.translation_rows) + len(self.rotation_rows)

    @functools.cached_property
    def translation_index(self) -> slice | np.ndarray:
        """``translation_rows`` as a slice when contiguous (a view), else an index array."""
        return _row_index(self.translation_rows)

    @functools.cached_property
    def rotation_index(self) -> slice | np.ndarray:
        """``rotation_rows`` as a slice when contiguous (a view), else an index array."""
        return _row_index(self.rotation_rows)


def _row_index(rows: tuple[int, ...]) -> slice | np.ndarray:
    if rows and rows == tuple(range(rows[0], rows[-1] + 1)):
        return slice(rows[0], rows[-1] + 1)
    return np.array(rows, dtype=int)


class FrameSlots:
    """Frame ids in the order of first use, one slot per frame.

    ``slots(frame)`` is the frame's index in ``slots.frames``, appended when new, so
    that each frame's Jacobian is fetched once and shared by the rows that use it.
    """

    def __init__(self) -> None:
        self.frames: list[int] = []

    def __call__(self, frame: int) -> int:
        """The slot of frame id ``frame``: its index in ``frames``, appended when new."""
        if frame not in self.frames:
            self.frames.append(frame)
        return self.frames.index(frame)


class ClosedLoopModel:
    """What is constant about a closed-loop mechanism.

    Args:
        name: The mechanism's name (for messages).
        tree: The open tree, all closures cut (a ``pin.Model``; not modified).
        closures: The compiled closures.
        idx_q_active: Configuration indices of the actuated joints (n_active,).
        idx_v_active: Their velocity indices (n_active,).
        idx_v_passive: Velocity indices of the passive degrees of freedom, in Pinocchio order.
        ee_frame_id: The end-effector frame, or None.
        task_coordinates: Names of the task coordinates (keys of :data:`TASK_ROWS`), or
            ``("pose",)`` (:data:`POSE`) for the full pose.
        singularity_tolerance: σ_min(A_p) below which a state is parallel-singular.
        idx_v_locked: Velocity indices held still: neither active nor passive (the
            locked idle motions, :mod:`parallel_adaptive.kinematics.idle`).
        idx_v_actuated: Velocity indices of every actuated joint, in the order of the
            torques; ``idx_v_active`` if None. Beyond the active ones, they are passive
            coordinates that also carry an actuator (redundant actuation).
    """

    def __init__(self, name: str, tree: pin.Model, closures: tuple[Closure, ...], idx_q_active: np.ndarray,
                 idx_v_active: np.ndarray, idx_v_passive: np.ndarray, ee_frame_id: int | None,
                 task_coordinates: tuple[str, ...], singularity_tolerance: float = 1e-7,
                 idx_v_locked: np.ndarray | None = None, idx_v_actuated: np.ndarray | None = None) -> None:
        self.name = name
        self.tree = tree
        self.closures = tuple(closures)
        self.idx_q_active = np.asarray(idx_q_active, dtype=int)
        self.idx_v_active = np.asarray(idx_v_active, dtype=int)
        self.idx_v_passive = np.asarray(idx_v_passive, dtype=int)
        self.idx_v_locked = np.zeros(0, dtype=int) if idx_v_locked is None else np.asarray(idx_v_locked, dtype=int)
        self.ee_frame_id = ee_frame_id
        self.task_coordinates = tuple(task_coordinates)
        #: whether the task is the full pose (values on SE(3), errors through the log map)
        self.pose_task = self.task_coordinates == (POSE,)
        names = tuple(TASK_ROWS) if self.pose_task else self.task_coordinates
        self.task_rows = np.array([TASK_ROWS[t] for t in names], dtype=int)
        #: rows of the task Jacobian, and of the task velocity and error
        self.task_dim = self.task_rows.size
        #: size of the task's values: 7 (translation, quaternion x, y, z, w) for a pose, else task_dim
        self.task_value_dim = 7 if self.pose_task else self.task_dim
        #: task_rows when every task coordinate is a translation (x, y, z), else None
        self.task_translation_index = self.task_rows if np.all(self.task_rows < 3) else None
        self.singularity_tolerance = float(singularity_tolerance)
        self.nv = tree.nv
        self.n_active = self.idx_v_active.size
        #: velocity indices of every actuated joint, in the order of the torques: the
        #: independent ones and, for a redundantly actuated mechanism, the dependent ones
        self.idx_v_actuated = self.idx_v_active if idx_v_actuated is None else np.asarray(idx_v_actuated, dtype=int)
        self.n_actuators = self.idx_v_actuated.size
        #: more actuators than independent coordinates: torques are distributed (dynamics.actuation)
        self.redundantly_actuated = self.n_actuators > self.n_active
        self.n_constraints = sum(c.dim for c in self.closures)
        self.square = self.idx_v_passive.size == self.n_constraints
        self.has_task = ee_frame_id is not None
        self._plan_rows()
        #: the tree without gravity: the second call of the polarized Slotine–Li regressor
        self.gravity_free_tree = pin.Model(tree)
        self.gravity_free_tree.gravity = pin.Motion.Zero()
        #: what the polarized regressor misses on ball, planar and free-flyer joints
        self.lie_group_correction = LieGroupCorrection(tree)
        #: the tree has a joint on which Pinocchio's computeCoriolisMatrix is wrong
        #: (:data:`PINOCCHIO_CORIOLIS_WRONG`): C is polarized instead
        self.coriolis_by_polarization = any(
            tree.joints[j].shortname() in PINOCCHIO_CORIOLIS_WRONG for j in range(1, tree.njoints))

    def _plan_rows(self) -> None:
        """Frames of a Jacobian pass, and the constant map from their Jacobians to the rows.

        The rows are the closures' translation rows and the task rows:
        ``X = selection · J``; the rotation rows are recorded in ``rotation_slots``.
        """
        slot = FrameSlots()
        translation, order, rotation_slots = [], [], []
        row = 0
        for closure in self.closures:
            s1, s2 = slot(closure.frame_ids[0]), slot(closure.frame_ids[1])
            for r in closure.translation_rows:
                translation.append((s1, s2, r))
                order.append(row)
                row += 1
            if closure.rotation_rows:
                rotation_slots.append((row, np.array(closure.rotation_rows, dtype=int), s1, s2))
                row += len(closure.rotation_rows)
        n_closure_frames = len(slot.frames)  # the end-effector's slot, if new, comes after
        task = list(self.task_rows) if self.has_task else []
        ee = slot(self.ee_frame_id) if task else None
        selection = np.zeros((len(translation) + len(task), len(slot.frames), 6))
        for i, (s1, s2, r) in enumerate(translation):
            selection[i, s1, r] += 1.0
            selection[i, s2, r] -= 1.0
        for i, r in enumerate(task):
            selection[len(translation) + i, ee, r] = 1.0
        self.frames = tuple(slot.frames)
        self.selection = selection.reshape(len(selection), 6 * len(slot.frames))
        #: the closure frames alone, and the map from their Jacobians to the translation rows
        self.closure_frames = self.frames[:n_closure_frames]
        self.closure_selection = selection[:len(translation), :n_closure_frames].reshape(
            len(translation), 6 * n_closure_frames)
        self.n_translation = len(translation)  # the rows of X before the task rows
        self.translation_order = np.array(order, dtype=int)
        self.rotation_slots = tuple(rotation_slots)

    def create_data(self) -> ClosedLoopData:
        """A new data: buffers, a ``pin.Data`` of the tree and views of its placements."""
        return ClosedLoopData(self)

    def require_end_effector(self) -> None:
        """Raise when the mechanism has no end-effector (no task)."""
        if not self.has_task:
            raise ParallelAdaptiveError(
                f"robot '{self.name}' has no end-effector; add 'end_effector: {{frame: ..., task: [...]}}' to "
                "its sidecar"
            )


class ClosedLoopData:
    """Buffers and results of the closed-loop functions for one :class:`ClosedLoopModel`.

    Attributes:
        model: The model it was made for.
        pin: The ``pin.Data`` of the tree.
        A, Adot: Constraint Jacobian and its rate at the last evaluation (n_constraints, nv).
        P, Pdot: Dependency matrix and its rate (nv, n_active); fresh arrays per evaluation.
        J_T, J_T_dot: Task Jacobian and its rate (task_dim, n_active); None without a task.
        sigma_bound: ``1/‖A_p⁻¹‖_F ≤ σ_min(A_p)`` of the last checked evaluation
            (inf without closures, NaN before one).
        orientation: Sign of det(A_p) at the last checked evaluation (square A_p).
    """

    def __init__(self, model: ClosedLoopModel) -> None:
        self.model = model
        self.pin = model.tree.createData()
        m, nv, na = model.n_constraints, model.nv, model.n_active
        self.A_buffer = np.zeros((m, nv))
        self.Adot_buffer = np.zeros((m, nv))
        self.P_identity = np.zeros((nv, na))
        self.P_identity[model.idx_v_active, np.arange(na)] = 1.0
        self.A = self.Adot = self.P = self.Pdot = self.J_T = self.J_T_dot = None
        if not m:  # no closure: the rows of A are none, at every state
            self.A = self.Adot = np.zeros((0, nv))
        self.sigma_bound = math.nan if m else math.inf
        self.orientation = 0.0
        #: functions of the assembly's solvers bound to this data, made on first use
        self.solvers: dict = {}
        self.checked_passive = None  # A_p of the last checked evaluation
        oMf = self.pin.oMf
        # views of the placements (each fetch through the bindings costs about 1 µs)
        self.rotation_views = [oMf[model.frames[s2]].rotation for _, _, _, s2 in model.rotation_slots]
        self.closure_views = [(c, *(oMf[f].translation for f in c.frame_ids), *(oMf[f].rotation for f in c.frame_ids))
                               for c in model.closures]
        ee = oMf[model.ee_frame_id] if model.has_task else None
        self.task_views = None if ee is None else (ee.translation, ee.rotation)

    def __reduce__(self) -> tuple[type[ClosedLoopData], tuple[ClosedLoopModel]]:
        # a copy is a new data of the same model, so that its views see its own pin.Data
        return type(self), (self.model,)
