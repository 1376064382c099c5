"""A closed-loop run's parts timed inside the run, and the same calls replayed alone.

A run's step costs more than its parts (controller step, plant step, measurement)
timed alone. This script tells whether the parts' inputs or the loop itself make
the difference: it times each part inside ``simulate``, keeps the calls' inputs,
and then replays the same calls, with the same inputs in the same order, part by
part. The replay of the controller uses its state at the end of the run.

    python benchmarks/loop_parts.py
    python benchmarks/loop_parts.py --robot delta --duration 1 --repeat 5
    python benchmarks/loop_parts.py --sweep

With ``--sweep`` it times instead the controller step alone, at the scenario's
initial state, with 0 kB to 4 MB of other data read between its calls: how much
the step depends on what the caches hold (CPU time, the reads' own time left
out; medians of 9 rounds of 300 calls).

All figures are µs of wall time per step (``time.perf_counter``, which the
timers' own overhead of about 0.2 µs per call adds to), with the speed probe of
``run.py`` before and after.
"""

from __future__ import annotations

import argparse
import statistics
import time

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np
import run

import parallel_adaptive as pa
from parallel_adaptive.simulation import ClosedLoopPlant

PARTS = (("controller", pa.AdaptiveBackstepping, "compute"), ("plant step", ClosedLoopPlant, "step_projected"),
         ("measurement", ClosedLoopPlant, "measure"))


class _Recorder:
    """Times one method of a class inside a run and keeps its calls' inputs."""

    def __init__(self, cls, name: str, keep: int):
        self.cls, self.name, self.keep = cls, name, keep
        self.original = getattr(cls, name)
        self.seconds, self.calls = 0.0, []

    def __enter__(self):
        original, calls, keep = self.original, self.calls, self.keep

        def timed(instance, *args, **kwargs):
            start = time.perf_counter()
            result = original(instance, *args, **kwargs)
            self.seconds += time.perf_counter() - start
            if len(calls) < keep:
                calls.append((instance, args, kwargs))
            return result

        setattr(self.cls, self.name, timed)
        return self

    def __exit__(self, *exc):
        setattr(self.cls, self.name, self.original)

    def replay(self) -> float:
        """µs per call of the kept calls, replayed alone in their order."""
        original = self.original
        start = time.perf_counter()
        for instance, args, kwargs in self.calls:
            original(instance, *args, **kwargs)
        return (time.perf_counter() - start) / len(self.calls) * 1e6


def measure(robot_name: str, duration: float) -> dict:
    """One run: µs per step of the loop and of each part, in the loop and replayed."""
    robot = pa.load_robot(robot_name)
    scenario, parametrization = run.scenario_parametrization(robot, "setpoint")
    q0 = scenario.initial_configuration(robot)
    steps = int(round(duration / run.DT))
    recorders = [_Recorder(cls, name, steps) for _, cls, name in PARTS]
    controller = pa.AdaptiveBackstepping(parametrization)
    for recorder in recorders:
        recorder.__enter__()
    try:
        start = time.perf_counter()
        pa.simulate(robot, controller, scenario.reference, duration=duration, dt=run.DT, q0=q0, progress=False)
        loop = (time.perf_counter() - start) / steps * 1e6
    finally:
        for recorder in recorders:
            recorder.__exit__()
    parts = {label: (recorder.seconds / len(recorder.calls) * 1e6, recorder.replay())
             for (label, _, _), recorder in zip(PARTS, recorders, strict=True)}
    return {"loop": loop, "parts": parts}


def sweep(robot_name: str, sizes_kb=(0, 64, 256, 1024, 4096), rounds: int = 9, calls: int = 300) -> dict:
    """CPU µs per controller step with ``size`` kB of other data read between calls."""
    robot = pa.load_robot(robot_name)
    scenario, parametrization = run.scenario_parametrization(robot, "setpoint")
    q = scenario.initial_configuration(robot)
    plant = ClosedLoopPlant(robot)
    measurement = plant.measure(0.0, q, np.zeros(robot.n_active))
    sample = scenario.reference.evaluate(0.0)
    controller = pa.AdaptiveBackstepping(parametrization)
    controller.reset(robot, measurement, scenario.reference)
    other = {size: np.random.default_rng(0).random(size * 1024 // 8) for size in sizes_kb}
    clock = time.process_time
    times = {size: [] for size in sizes_kb}
    for _ in range(rounds):
        for size, data in other.items():
            start, reading = clock(), 0.0
            for _ in range(calls):
                controller.compute(measurement, sample)
                if size:
                    before = clock()
                    data.sum()
                    reading += clock() - before
            times[size].append((clock() - start - reading) / calls * 1e6)
    return {size: statistics.median(values) for size, values in times.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="five_bar")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run (default: 3)")
    parser.add_argument("--repeat", type=int, default=3, help="runs (default: 3)")
    parser.add_argument("--sweep", action="store_true",
                        help="the controller step alone, with other data read between calls")
    args = parser.parse_args(argv)
    if args.sweep:
        print(f"{args.robot}, backstepping step alone: CPU µs per call, other data read between calls")
        print(f"speed probe {run.speed_probe():.1f} µs at the start")
        for size, microseconds in sweep(args.robot).items():
            print(f"{size:5d} kB read between calls: {microseconds:7.1f} µs")
        print(f"speed probe {run.speed_probe():.1f} µs at the end")
        return 0
    print(f"{args.robot}, setpoint, backstepping: µs per step, in the loop / replayed alone")
    print(f"speed probe {run.speed_probe():.1f} µs at the start")
    labels = [label for label, _, _ in PARTS]
    print(f"{'run':>3s} {'loop':>7s} " + " ".join(f"{label:>17s}" for label in labels))
    for index in range(args.repeat):
        result = measure(args.robot, args.duration)
        cells = " ".join(f"{inside:7.1f} / {alone:7.1f}" for inside, alone in result["parts"].values())
        print(f"{index + 1:3d} {result['loop']:7.1f} {cells}", flush=True)
    print(f"speed probe {run.speed_probe():.1f} µs at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
