"""The recording of a closed-loop run: its samples, in memory or streamed to disk, and its result."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable

from ..controllers.interface import Controller
from ..kinematics.robot import ParallelRobot
from .checks import RunSettings
from .plant import ClosedLoopPlant
from .results import SimulationResult, load_result, pack_interrupted, pack_streamed
from .stepper import Stepper


class Recorder:
    """Records one plant step in ``record_every`` into a preallocated result.

    With ``settings.stream_to``, the samples are written to memory-mapped files in
    ``settings.parts`` as the run goes, and packed into the ``.npz`` file at the end
    (or when the run raises, see :meth:`interrupt`). Allocate it after the
    controller's reset: the size of its state is read then.

    Args:
        robot: The simulated robot.
        controller: The run's controller (its name, settings and state size go
            into the result).
        plant: The plant, for the energy.
        settings: The run's checked settings.

    Attributes:
        result: The result being recorded.
        bar: The progress bar (tqdm), or None.
    """

    __slots__ = ("plant", "settings", "record_energy", "on_sample", "result", "bar")

    def __init__(self, robot: ParallelRobot, controller: Controller | Callable, plant: ClosedLoopPlant,
                 settings: RunSettings):
        self.plant, self.settings = plant, settings
        self.record_energy = settings.record_energy
        self.on_sample = settings.on_sample
        self.result = SimulationResult.allocate(
            robot, n_records=settings.n_steps // settings.record_every + 1,
            with_reference=settings.sample_reference is not None, controller=controller, dt=settings.dt,
            control_period=settings.control_period, energy=settings.record_energy, directory=settings.parts,
        )
        self.bar = None
        if settings.progress:
            from tqdm import tqdm

            self.bar = tqdm(total=settings.n_steps, desc=f"simulate {robot.name}", unit="step", file=sys.stderr,
                            mininterval=0.5)

    def record(self, stepper: Stepper) -> None:
        """Record the stepper's current sample and pass it to ``on_sample``."""
        measurement, sample, output = stepper.measurement, stepper.sample, stepper.output
        self.result.record(measurement, stepper.tau, sample, stepper.estimates,
                           self.plant.energy(measurement.q, measurement.v) if self.record_energy else None,
                           output.signals if output is not None else None)
        if self.on_sample is not None:
            self.on_sample(measurement, sample)

    def interrupt(self, t: float, error: BaseException) -> None:
        """A streamed run raised ``error`` at time t [s]: pack its samples so far.

        They are packed as a result of status ``"interrupted"``, the parts removed,
        and ``error`` gets a note saying where the samples are (see
        :func:`~parallel_adaptive.simulation.results.pack_interrupted`). Nothing for
        a run kept in memory.
        """
        settings = self.settings
        if settings.parts is not None:
            pack_interrupted(self.result, settings.stream_to, settings.parts, t, error)

    def close(self) -> None:
        """Close the progress bar."""
        if self.bar is not None:
            self.bar.close()

    def finish(self, status: str, message: str) -> SimulationResult:
        """The run's result, trimmed to the recorded samples, with its status and message.

        A streamed run is packed into its ``.npz`` file, its parts removed, and the
        result read back from the file.

        Raises:
            OutputError: The streamed run's file cannot be written; the parts stay.
        """
        result, self.result = self.result.finish(status, message), None
        settings = self.settings
        if settings.parts is None:
            return result
        path = pack_streamed(result, settings.stream_to, settings.parts)
        del result  # close the memory maps before removing their files
        shutil.rmtree(settings.parts, ignore_errors=True)
        return load_result(path)
