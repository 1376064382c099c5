"""Per-call CPU time of this checkout against an earlier commit, in one process.

Two processes on a shared machine can run at speeds that differ by tens of per
cent, and the speed of one process drifts over seconds. Separate runs of old and
new code therefore cannot resolve a change of a few per cent. This script imports
both versions into the same process: the earlier commit's ``parallel_adaptive``
and ``robots/`` are extracted with ``git archive`` into a temporary directory,
under the package name ``parallel_adaptive_<commit>`` (the package uses relative
imports only). Each call of old and new then runs in alternating rounds of a few
milliseconds, and the median over the rounds of the per-round ratio old/new is
reported: a drift of the machine's speed affects both sides of a round alike.

Both sides build their robot, scenario, parametrization and controller with their
own API, from the same robot and scenario names, and the script first checks that
they compute the same torques.

    python benchmarks/compare.py a27d131
    python benchmarks/compare.py HEAD~3 --robots five_bar delta --rounds 31
    python benchmarks/compare.py a27d131 --robots five_bar --runs
    python benchmarks/compare.py a27d131 --robots five_bar --runs --duration 10
"""

from __future__ import annotations

import argparse
import importlib
import io
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np

import parallel_adaptive as pa

ROOT = Path(__file__).resolve().parents[1]


def import_commit(revision: str, directory: Path):
    """The package of ``revision``, imported as ``parallel_adaptive_<commit>``."""
    commit = subprocess.run(["git", "rev-parse", "--short", revision], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()
    archive = subprocess.run(["git", "archive", commit, "parallel_adaptive", "robots"], cwd=ROOT, check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(directory, filter="data")
    name = f"parallel_adaptive_{commit}"
    (directory / "parallel_adaptive").rename(directory / name)
    sys.path.insert(0, str(directory))
    return commit, importlib.import_module(name)


def submodule(package, *names: str):
    """The first of ``names`` that the package has (module paths moved between versions)."""
    for name in names:
        try:
            module = importlib.import_module(f"{package.__name__}.{name}")
        except ModuleNotFoundError:
            continue
        if name != "simulation" or hasattr(module, "ClosedLoopPlant"):
            return module
    raise ModuleNotFoundError(f"{package.__name__} has none of {names}")


def calls(package, robot_name: str, runs: bool = False, duration: float = 1.0) -> tuple[dict, np.ndarray]:
    """The timed calls of one version, and its backstepping torque at the test state."""
    scenarios = submodule(package, "description.scenarios", "scenarios")
    simulation = submodule(package, "simulation.plant", "simulation.simulate", "simulation")
    robot = package.load_robot(robot_name)
    scenario = scenarios.load_scenario(robot)
    adaptation = scenario.adaptation
    parametrization = package.LinearParametrization(scenario.nominal_robot(robot), adaptation.uncertain,
                                                    inertia=adaptation.inertia)
    rng = np.random.default_rng(0)
    q = robot.default_configuration()
    v_active = 0.2 * rng.standard_normal(robot.n_active)
    tau = 0.01 * rng.standard_normal(robot.n_actuators)
    plant = simulation.ClosedLoopPlant(robot)
    measurement = plant.measure(0.0, q, v_active)
    sample = scenario.reference.evaluate(0.0)
    controller = package.AdaptiveBackstepping(parametrization)
    controller.reset(robot, measurement, scenario.reference)
    timed = {
        "backstepping step": lambda: controller.compute(measurement, sample),
        "measurement": lambda: plant.measure(0.0, q, v_active),
        "RK4 plant step": lambda: plant.step_projected(q, v_active, tau, 1e-3, v=measurement.v),
    }
    if runs:
        timed[f"{duration:g} s closed loop"] = lambda: package.simulate(
            robot, package.AdaptiveBackstepping(parametrization), scenario.reference, duration=duration, dt=1e-3,
            progress=False)
    return timed, controller.compute(measurement, sample).tau


def alternate(old, new, number: int, rounds: int) -> tuple[float, float, float]:
    """Median µs per call of old and new, and the median of the per-round ratios."""
    clock = time.process_time
    times_old, times_new = [], []
    for _ in range(rounds):
        for call, times in ((old, times_old), (new, times_new)):
            start = clock()
            for _ in range(number):
                call()
            times.append((clock() - start) / number * 1e6)
    ratios = [a / b for a, b in zip(times_old, times_new, strict=True)]
    return statistics.median(times_old), statistics.median(times_new), statistics.median(ratios)


def _time(microseconds: float) -> str:
    return f"{microseconds:7.1f}µs" if microseconds < 1e5 else f"{microseconds * 1e-6:8.3f}s"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="the earlier commit (any git revision)")
    parser.add_argument("--robots", nargs="+", default=["five_bar", "three_rrr", "delta"], metavar="NAME")
    parser.add_argument("--rounds", type=int, default=21, help="alternating rounds per call (default: 21)")
    parser.add_argument("--round-time", type=float, default=0.02, help="seconds per round and side (default: 0.02)")
    parser.add_argument("--runs", action="store_true",
                        help="also closed-loop runs of the backstepping controller (7 rounds, one run each)")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds of a run (default: 1)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as directory:
        commit, old_package = import_commit(args.revision, Path(directory))
        print(f"CPU time per call, this checkout against {commit}; {args.rounds} alternating rounds, medians")
        print(f"{'robot':10s} {'call':18s} {commit:>9s} {'now':>9s} {'ratio':>7s}")
        for name in args.robots:
            old, tau_old = calls(old_package, name, args.runs, args.duration)
            new, tau_new = calls(pa, name, args.runs, args.duration)
            difference = float(np.abs(tau_old - tau_new).max() / max(1.0, np.abs(tau_old).max()))
            for label in new:
                start = time.process_time()
                new[label]()
                elapsed = time.process_time() - start
                number = max(1 if elapsed > 0.1 else 3, round(args.round_time / max(elapsed, 1e-6)))
                rounds = 7 if elapsed > 0.1 else args.rounds
                a, b, ratio = alternate(old[label], new[label], number, rounds)
                print(f"{name:10s} {label:18s} {_time(a)} {_time(b)} {ratio:6.2f}×")
            print(f"{name:10s} relative torque difference {difference:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
