"""The compiled per-step path against the Python one it replaced, in one run.

For every robot with a scenario, this script times in alternating runs (µs per
call, CPU medians):

* the backstepping step, compiled (``AdaptiveBackstepping.compute`` with its compiled
  law) against the Python per-step code (``compiled = False`` on the Python
  SampleBatch, ``tests/oracles/lifting.BatchedPython``), with the largest difference
  of their torques, and the computed-torque step compiled against its Python code;
* the Pinocchio floor: the rigid-body passes of the compiled step alone (every sample's
  ``computeJointJacobiansTimeVariation`` and frame Jacobians, and its one-pass
  Slotine–Li regressor), made from C++ on the same data;

then a 10 s closed-loop run of the five-bar (set point, backstepping, 1 kHz control,
RK4 plant at 1 ms) with the compiled loop and with the Python loop, and a campaign
(five-bar, backstepping, perturbed lengths and masses, serial executor) with both
loops, each run building its parametrization, and with the compiled loop and the
runs sharing one (the default): runs per minute.

Usage::

    python benchmarks/compiled.py              # about 5 minutes on a shared 2-core machine
    python benchmarks/compiled.py --quick      # about 2 minutes
    python benchmarks/compiled.py --json benchmarks/results/compiled.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import checkout  # noqa: F401,E402  (this checkout's parallel_adaptive)
from oracles.lifting import BatchedPython  # noqa: E402
from run import Budget, _ratio, measure, scenario_parametrization  # noqa: E402

import parallel_adaptive as pa  # noqa: E402
from parallel_adaptive.experiments.campaigns import runner as campaign_runner  # noqa: E402
from parallel_adaptive.simulation import ClosedLoopPlant  # noqa: E402
from parallel_adaptive.simulation import loop as simulation_loop  # noqa: E402

ROBOTS = ("five_bar", "three_rrr", "delta", "delta_ss", "double_pendulum", "stewart", "panda", "redundant_five_bar")
DT = 1e-3


def step_comparison(name: str, budget: Budget) -> dict:
    """The compiled backstepping step, the Python one and the Pinocchio floor of robots/<name>."""
    robot = pa.load_robot(name)
    q = robot.default_configuration()
    rng = np.random.default_rng(0)
    v_active = 0.2 * rng.standard_normal(robot.n_active)
    scenario, parametrization = scenario_parametrization(robot)
    measurement = ClosedLoopPlant(robot).measure(0.0, q, v_active)
    sample = scenario.reference.evaluate(0.0)
    compiled = pa.AdaptiveBackstepping(parametrization)
    python = pa.AdaptiveBackstepping(BatchedPython(parametrization))
    python.compiled = False
    nominal = scenario.nominal_robot(robot)
    torque_c, torque_p = pa.ComputedTorque(nominal), pa.ComputedTorque(nominal)
    torque_p.compiled = False
    for controller in (compiled, python, torque_c, torque_p):
        controller.reset(robot, measurement, scenario.reference)
    assert compiled.law is not None and python.law is None and torque_c.law is not None and torque_p.law is None
    kernel = parametrization.kernel
    fast, slow, floor, ct_fast, ct_slow = measure(
        lambda: compiled.compute(measurement, sample), lambda: python.compute(measurement, sample),
        kernel.pinocchio_calls, lambda: torque_c.compute(measurement, sample),
        lambda: torque_p.compute(measurement, sample), budget=budget)
    tau_c, tau_p = compiled.compute(measurement, sample).tau, python.compute(measurement, sample).tau
    return {"robot": name, "compiled_us": fast.cpu_median, "python_us": slow.cpu_median,
            "ratio": _ratio(slow, fast, "cpu"), "pinocchio_floor_us": floor.cpu_median,
            "largest_difference": float(np.abs(tau_c - tau_p).max() / np.abs(tau_p).max()),
            "computed_torque_compiled_us": ct_fast.cpu_median, "computed_torque_python_us": ct_slow.cpu_median,
            "computed_torque_ratio": _ratio(ct_slow, ct_fast, "cpu")}


def _with_loop(compiled: bool, call):
    """``call()`` with the compiled loop, or with the Python loop only."""
    original = simulation_loop.compiled_loop
    if not compiled:
        simulation_loop.compiled_loop = lambda *args: None
    try:
        return call()
    finally:
        simulation_loop.compiled_loop = original


def closed_loop_runs(duration: float, repeat: int) -> dict:
    """CPU seconds of the five-bar's set point under backstepping, compiled and Python loops alternating."""
    robot = pa.load_robot("five_bar")
    scenario, parametrization = scenario_parametrization(robot, "setpoint")
    q0 = scenario.initial_configuration(robot)
    times = {True: [], False: []}
    errors = {}
    for _ in range(repeat):
        for compiled in (True, False):
            controller = pa.AdaptiveBackstepping(parametrization)
            start = time.process_time()
            result = _with_loop(compiled, lambda c=controller: pa.simulate(
                robot, c, scenario.reference, duration=duration, dt=DT, q0=q0, progress=False))
            times[compiled].append(time.process_time() - start)
            errors[compiled] = float(np.linalg.norm(result.x[-1] - scenario.reference.evaluate(duration).position))
    compiled, python = statistics.median(times[True]), statistics.median(times[False])
    return {"duration": duration, "compiled_cpu_s": compiled, "python_cpu_s": python,
            "compiled_runs_s": times[True], "python_runs_s": times[False], "ratio": python / compiled,
            "real_time_factor": duration / compiled, "final_error_compiled": errors[True],
            "final_error_python": errors[False]}


def campaign_rates(runs: int, duration: float) -> dict:
    """Runs per minute (CPU) of one serial campaign: Python loop and compiled loop, each run building its
    parametrization, then the compiled loop with the runs sharing it (the campaigns' default)."""
    original = campaign_runner._parametrizations
    rates = {}
    for label, compiled, shared in (("python", False, False), ("compiled", True, False),
                                    ("compiled_shared", True, True)):
        campaign_runner._parametrizations = original if shared else dict
        original().clear()
        start = time.process_time()
        try:
            result = _with_loop(compiled, lambda: pa.run_campaign(
                "five_bar", runs, "backstepping", perturb="lengths=0.05,masses=0.1", duration=duration,
                executor="serial", progress=False, report=False))
        finally:
            campaign_runner._parametrizations = original
        elapsed = time.process_time() - start
        rates[label] = {"cpu_s": elapsed, "runs_per_minute": 60.0 * runs / elapsed,
                        "completed": int(sum(1 for row in result.rows if row["status"] == "completed"))}
    return {"runs": runs, "duration": duration, **rates}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 runs of 10 ms per timing, shorter runs")
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    args = parser.parse_args(argv)
    budget = Budget(3, 0.01) if args.quick else Budget(9, 0.04)
    warnings.simplefilter("ignore")
    steps = [step_comparison(name, budget) for name in ROBOTS]
    five = next(s for s in steps if s["robot"] == "five_bar")
    print("| robot | backstepping compiled [µs] | Python [µs] | ratio | Pinocchio floor [µs] | / five-bar's "
          "| difference | computed torque compiled [µs] | Python [µs] | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for s in steps:
        print(f"| {s['robot']} | {s['compiled_us']:.1f} | {s['python_us']:.1f} | {s['ratio']:.2f} × | "
              f"{s['pinocchio_floor_us']:.1f} | {s['compiled_us'] / five['compiled_us']:.2f} × | "
              f"{s['largest_difference']:.1e} | {s['computed_torque_compiled_us']:.1f} | "
              f"{s['computed_torque_python_us']:.1f} | {s['computed_torque_ratio']:.2f} × |")
    run = closed_loop_runs(10.0, 3 if not args.quick else 1)
    print(f"\n10 s five-bar closed loop: compiled loop {run['compiled_cpu_s']:.3f} s CPU "
          f"(runs {', '.join(f'{t:.3f}' for t in run['compiled_runs_s'])}; real-time factor "
          f"{run['real_time_factor']:.0f}), Python loop {run['python_cpu_s']:.3f} s ({run['ratio']:.1f} ×); "
          f"final |e| {run['final_error_compiled']:.2e} / {run['final_error_python']:.2e}")
    campaign = campaign_rates(4 if args.quick else 8, 2.0)
    print(f"campaign of {campaign['runs']} five-bar runs of {campaign['duration']:g} s, serial, runs per minute: "
          f"Python loop {campaign['python']['runs_per_minute']:.0f}, compiled loop "
          f"{campaign['compiled']['runs_per_minute']:.0f}, compiled loop with a shared parametrization "
          f"{campaign['compiled_shared']['runs_per_minute']:.0f}")
    figures = {"steps": steps, "closed_loop": run, "campaign": campaign}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return figures


if __name__ == "__main__":
    main()
