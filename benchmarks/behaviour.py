"""Torques and trajectories of this checkout against an earlier commit.

A refactoring must not change what the library computes. For every robot with a
scenario and every controller, this script runs the same closed-loop simulation
with both versions, imported side by side (as ``compare.py`` does), and reports
the largest difference of the recorded torques, configurations, velocities and
estimates, relative to their size: 0 when bit-identical.

    python benchmarks/behaviour.py b2a33a4
    python benchmarks/behaviour.py HEAD~5 --duration 2 --robots five_bar
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np
from compare import import_commit, submodule

import parallel_adaptive as pa

CONTROLLERS = ("backstepping", "adaptive-jacobian", "computed-torque", "pd-gravity")


def run(package, robot_name: str, controller_name: str, duration: float) -> dict[str, np.ndarray]:
    """One version's run of the robot's first scenario under one controller."""
    scenarios = submodule(package, "description.scenarios", "scenarios")
    robot = package.load_robot(robot_name)
    scenario = scenarios.load_scenario(robot)
    if controller_name in ("backstepping", "adaptive-jacobian"):
        adaptation = scenario.adaptation
        par = package.LinearParametrization(scenario.nominal_robot(robot), adaptation.uncertain,
                                            inertia=adaptation.inertia)
        kind = package.AdaptiveBackstepping if controller_name == "backstepping" else package.AdaptiveJacobian
        controller = kind(par)
    else:
        kind = package.ComputedTorque if controller_name == "computed-torque" else package.PDGravity
        controller = kind(robot)
    result = package.simulate(robot, controller, scenario.reference, duration=duration, dt=1e-3,
                              q0=scenario.initial_configuration(robot), progress=False)
    arrays = {"tau": result.tau, "q": result.q, "v": result.v}
    if getattr(result, "estimates", None) is not None and result.estimates.size:
        arrays["estimates"] = result.estimates
    return arrays


ARRAYS = ("tau", "q", "v", "estimates")


def differences(old: dict, new: dict) -> dict[str, float]:
    """Largest difference of each recorded array, relative to max(1, its largest entry)."""
    result = {}
    for key in new:
        a, b = old[key], new[key]
        if a.shape != b.shape:
            result[key] = float("inf")
        else:
            result[key] = float(np.abs(a - b).max() / max(1.0, np.abs(a).max())) if a.size else 0.0
    return result


def _shown(value: float | None) -> str:
    if value is None:
        return "-"
    return "identical" if value == 0.0 else f"{value:.1e}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="the earlier commit (any git revision)")
    parser.add_argument("--robots", nargs="+", default=["five_bar", "three_rrr", "delta", "double_pendulum"],
                        metavar="NAME")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds per run (default: 1)")
    args = parser.parse_args(argv)
    largest = 0.0
    with tempfile.TemporaryDirectory() as directory:
        commit, old_package = import_commit(args.revision, Path(directory))
        print(f"largest relative difference of the recorded arrays, this checkout against {commit}, "
              f"{args.duration:g} s runs")
        print(f"{'robot':16s} {'controller':18s}" + "".join(f"{key:>11s}" for key in ARRAYS))
        for name in args.robots:
            for controller in CONTROLLERS:
                old, new = run(old_package, name, controller, args.duration), run(pa, name, controller, args.duration)
                found = differences(old, new)
                largest = max(largest, *found.values())
                print(f"{name:16s} {controller:18s}" + "".join(f"{_shown(found.get(key)):>11s}" for key in ARRAYS))
    print(f"largest: {largest:.1e}")
    return 0 if largest <= 1e-12 else 1


if __name__ == "__main__":
    sys.exit(main())
