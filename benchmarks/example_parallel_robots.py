"""Load every robot of a checkout of Gepetto's example-parallel-robots, unchanged.

For each robot folder with a ``robot.yaml``: load it, report its sizes and idle
motions, run closed-loop forward kinematics at displaced actuators, and a
zero-torque simulation, and report the closure residual at the end (the drift).
The run is without gravity, the actuators started at ``--speed`` rad/s, so that
the mechanism coasts (under gravity these legs fall into their singular poses
within a fraction of a second; ``--gravity`` runs that instead)::

    git clone https://github.com/Gepetto/example-parallel-robots
    python benchmarks/example_parallel_robots.py example-parallel-robots/robots

The robots are not part of this project; the tests use small robots of their own
with the same constructs (tests/test_mechanisms.py).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import checkout  # noqa: F401,E402  (this checkout's parallel_adaptive)

import parallel_adaptive as pa  # noqa: E402


def check(path: Path, duration: float, speed: float, gravity: bool) -> str:
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = pa.load_robot(path)
    q0 = robot.default_configuration()
    q = robot.forward_kinematics(q0[robot.idx_q_active] + 0.01, q0)
    fk = float(np.max(np.abs(robot.constraint_residual(q)), initial=0.0))
    plant = robot if gravity else robot.with_gravity([0.0, 0.0, 0.0])
    result = pa.simulate(plant, lambda t, q, v: np.zeros(robot.n_actuators), duration=duration, dt=1e-3, q0=q0,
                         v_active0=np.full(robot.n_active, speed), record_energy=True, progress=False)
    energy = float(np.max(np.abs(result.energy - result.energy[0])) / max(abs(result.energy[0]), 1e-300))
    drift = float(np.max(np.abs(robot.constraint_residual(result.q[-1])), initial=0.0))
    notes = f"; {len(caught)} warning(s)" if caught else ""
    return (f"nq {robot.nq:3d} nv {robot.nv:3d} actuated {robot.n_active:2d} idle {len(robot.locked_coordinates):2d}"
            f"  FK residual {fk:.1e}  run {result.status}, {result.t[-1]:.2f} s, closure drift {drift:.1e}, "
            f"energy drift {energy:.1e}"
            f"  ({time.perf_counter() - start:.1f} s{notes})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("robots", type=Path, help="the robots/ folder of an example-parallel-robots checkout")
    parser.add_argument("--duration", type=float, default=0.5, help="zero-torque run [s]")
    parser.add_argument("--speed", type=float, default=0.2, help="initial actuator rates [rad/s or m/s]")
    parser.add_argument("--gravity", action="store_true", help="keep the robots' gravity")
    args = parser.parse_args()
    sidecars = sorted(args.robots.rglob("robot.yaml"))
    loaded = 0
    for sidecar in sidecars:
        name = str(sidecar.parent.relative_to(args.robots))
        try:
            print(f"{name:24s} {check(sidecar, args.duration, args.speed, args.gravity)}", flush=True)
            loaded += 1
        except pa.ParallelAdaptiveError as error:
            print(f"{name:24s} REFUSED {type(error).__name__}: {error}", flush=True)
    print(f"{loaded} of {len(sidecars)} robots load and run")


if __name__ == "__main__":
    main()
