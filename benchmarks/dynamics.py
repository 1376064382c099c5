"""Timing of the closed-loop dynamics, regressors and controllers of every robot.

Per robot (median, min and max over repeated runs, µs per call):

* ``forward_dynamics`` at an assembled state, and one RK4 plant step at dt = 1 ms;
* the closed-loop Slotine–Li regressor ``Y1`` of the robot's own model;
* the lifted, base-parameter ``Y1`` and ``Y7`` of the scenario's parametrization;
* one controller step of each controller (backstepping, adaptive Jacobian,
  computed torque);

and, for the five-bar, the wall time and real-time factor of a 10 s closed-loop
set-point run of the backstepping controller (1 kHz control, RK4 plant at 1 ms).

Usage::

    python benchmarks/dynamics.py
    python benchmarks/dynamics.py --robots five_bar --json benchmarks/results/dynamics.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kinematics import discover_robots, environment  # noqa: E402
from kinematics import time_runs as _time_runs  # noqa: E402

import parallel_adaptive as pa  # noqa: E402
from parallel_adaptive import dynamics as dyn  # noqa: E402
from parallel_adaptive import regressors as rg  # noqa: E402
from parallel_adaptive.scenarios import load_scenario, scenario_names  # noqa: E402
from parallel_adaptive.simulation import ClosedLoopPlant  # noqa: E402


def time_runs(call, number: int, repeat: int):
    """Median, min and max time per call of ``call()`` [µs]."""

    def run(n):
        for _ in range(n):
            call()

    return _time_runs(run, number, repeat)


def benchmark_robot(name: str, number: int, repeat: int) -> dict:
    robot = pa.load_robot(name)
    rng = np.random.default_rng(0)
    data = robot.model.createData()
    q = robot.default_configuration()
    va = 0.2 * rng.standard_normal(robot.n_active)
    v = robot.velocity(q, va)
    tau = 0.01 * rng.standard_normal(robot.n_active)
    w, w_dot = rng.standard_normal((2, robot.n_active))
    plant = ClosedLoopPlant(robot)
    rows = {
        "forward dynamics": time_runs(lambda: dyn.forward_dynamics(robot, data, q, va, tau), number, repeat),
        "RK4 step (1 ms)": time_runs(lambda: plant.step(q, va, tau, 1e-3), number, repeat),
        "Y1 (own model)": time_runs(lambda: rg.dynamic_regressor(robot, data, q, v, w, w_dot), number, repeat),
    }
    if scenario_names(robot):
        scenario = load_scenario(robot)
        nominal = scenario.nominal_robot(robot)
        par = pa.LinearParametrization(nominal, scenario.adaptation.uncertain, inertia=scenario.adaptation.inertia)
        rows["Y1 lifted, base"] = time_runs(lambda: par.dynamic_regressor(q, v, w, w_dot), number, repeat)
        rows["Y7"] = time_runs(lambda: par.kinematic_regressor(q, va), number, repeat)
        measurement = plant.measure(0.0, q, va)
        sample = scenario.reference.evaluate(0.0)
        controllers = {
            "step backstepping": pa.AdaptiveBackstepping(par),
            "step adaptive Jacobian": pa.AdaptiveJacobian(par),
            "step computed torque": pa.ComputedTorque(robot),
        }
        for label, controller in controllers.items():
            controller.reset(robot, measurement, scenario.reference)
            rows[label] = time_runs(lambda c=controller: c.compute(measurement, sample), number, repeat)
        rows["_parametrization"] = repr(par)
    return rows


def closed_loop_run(duration: float = 10.0) -> dict:
    robot = pa.load_robot("five_bar")
    scenario = load_scenario(robot, "setpoint")
    par = pa.LinearParametrization(scenario.nominal_robot(robot), scenario.adaptation.uncertain)
    q0 = scenario.initial_configuration(robot)
    start = time.perf_counter()
    result = pa.simulate(robot, pa.AdaptiveBackstepping(par), scenario.reference, duration=duration, q0=q0,
                         progress=False)
    wall = time.perf_counter() - start
    return {"duration": duration, "wall_time": wall, "real_time_factor": duration / wall, "status": result.status}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", help="robot names (default: all in robots/)")
    parser.add_argument("--number", type=int, default=50, help="calls per run")
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement")
    parser.add_argument("--no-run", action="store_true", help="skip the 10 s closed-loop run")
    parser.add_argument("--json", type=Path, help="write the results to this file")
    args = parser.parse_args(argv)
    names = args.robots or discover_robots()
    report = {"environment": environment(), "robots": {}}
    for name in names:
        rows = benchmark_robot(name, args.number, args.repeat)
        report["robots"][name] = {k: (v.__dict__ if hasattr(v, "__dict__") else v) for k, v in rows.items()}
        print(f"\n{name}  {rows.pop('_parametrization', '')}")
        print(f"  {'quantity':26s} {'median':>10s} {'min':>10s} {'max':>10s}   [µs]")
        for label, timing in rows.items():
            print(f"  {label:26s} {timing.median:10.1f} {timing.min:10.1f} {timing.max:10.1f}")
    if not args.no_run:
        run = closed_loop_run()
        report["closed_loop_run"] = run
        print(f"\nfive_bar, backstepping, 10 s set point: {run['wall_time']:.2f} s wall, "
              f"real-time factor {run['real_time_factor']:.2f} ({run['status']})")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
