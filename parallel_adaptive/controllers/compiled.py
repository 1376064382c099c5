"""What the controllers with a compiled law share (:mod:`parallel_adaptive.native`).

A controller made of this mixin makes its compiled law at each reset
(:meth:`CompiledLaw.compile_law`, from the subclass's :meth:`CompiledLaw.make_law`),
and its ``compute`` returns :meth:`CompiledLaw.compiled_output` when it has one. The
law writes the torques, the state's rate and the signals into one array, which the
output slices. A state where the compiled law cannot be evaluated (a singular
Jacobian) is left to the controller's Python code, which raises the error with its
message. The Python per-step code stays for ``compiled = False`` (the tests' oracle)
and for a subclass that overrides a per-step method.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import native
from ..kinematics.pose import placement_vector
from .interface import ControlOutput, MeasuredState

if TYPE_CHECKING:
    from ..references import ReferenceSample


class CompiledLaw:
    """The compiled law of a controller: made at reset, evaluated by ``compute``, remade by a copy.

    Attributes:
        compiled: Whether a reset makes the compiled law (set False for the Python code).
        law: The compiled law of this run, or None (before a reset, or Python code).
    """

    compiled = True
    law = None
    #: the Python per-step methods the compiled law stands for: a subclass that overrides one keeps Python
    per_step_methods: tuple[str, ...] = ("compute",)

    @property
    def compilable(self) -> bool:
        """Whether the compiled law computes this controller's law.

        True for the library's class, and for a subclass of it that overrides none of
        its per-step methods.
        """
        cls = type(self)
        library = next(c for c in cls.__mro__ if c.__module__.startswith("parallel_adaptive."))
        return all(getattr(cls, name, None) is getattr(library, name, None) for name in self.per_step_methods)

    def make_law(self):
        """The compiled law for this run (a ``native.kernels.TaskLaw``); to be provided by subclasses."""
        raise NotImplementedError

    def signal_sizes(self) -> list[tuple[str, int]]:
        """The names and sizes of the signals the law records, in its order; to be provided by subclasses."""
        raise NotImplementedError

    def compile_law(self) -> None:
        """Make the compiled law with this run's settings: call at the end of the reset."""
        self.law = None
        if not (self.compiled and self.compilable):
            return
        law = self.make_law()
        if self.redundant_task:
            law.set_posture(self.posture.target)
        names = [name for name, _ in self.signal_sizes()]
        sizes = np.cumsum([0, self.robot.n_actuators, self.state.size] + [size for _, size in self.signal_sizes()])
        parts = [slice(int(a), int(b)) for a, b in zip(sizes[:-1], sizes[1:], strict=True)]
        self._output_size, self._output_parts, self._signal_names = int(sizes[-1]), parts, names
        self.law = law

    def signal_slices(self) -> dict[str, slice]:
        """Where each signal lies in the law's signals (after the torques and the state's rate)."""
        start = self._output_parts[2].start
        return {name: slice(part.start - start, part.stop - start)
                for name, part in zip(self._signal_names, self._output_parts[2:], strict=True)}

    def compiled_output(self, measurement: MeasuredState, sample: ReferenceSample) -> ControlOutput:
        """The compiled law at one measurement: torques, the state's rate and the signals."""
        law, out = self.law, np.empty(self._output_size)
        position = placement_vector(sample.position) if self.robot.pose_task else sample.position
        status = law.compute(measurement.q, measurement.v, measurement.x, measurement.x_dot, position,
                             sample.velocity, sample.acceleration, self.state, out)
        if status != native.OK:
            return self.python_output(measurement, sample)
        tau, rate, *signals = (out[part] for part in self._output_parts)
        return ControlOutput(tau=tau, state_derivative=rate, signals=dict(zip(self._signal_names, signals,
                                                                              strict=True)))

    def python_output(self, measurement: MeasuredState, sample: ReferenceSample) -> ControlOutput:
        """The step by the Python code: where the compiled law stops, it raises the error with its message."""
        law, self.law = self.law, None
        try:
            return self.compute(measurement, sample)
        finally:
            self.law = law

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["law"] = self.law is not None  # a compiled object: a copy makes its own
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        compiled = state.pop("law", False)
        self.__dict__.update(state)
        if compiled:
            self.compile_law()
