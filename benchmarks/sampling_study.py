"""Error and Lyapunov function against the control period: the study of docs/gains.md.

For the five-bar (revolute actuators) and the Stewart platform (prismatic actuators),
the default set point of each (true plant ``actual``, the controller on the nominal
model) is run with the backstepping law at control rates of 1, 2, 5 and 10 kHz (the
plant step equal to the control period), with the scale-free default gains and with
the paper's raw gains. Printed as a Markdown table: the final and RMS task errors,
``V`` at the start and the end, the largest rise of ``V`` between two samples 1 ms
apart (relative to ``V(0)``), the margin of the sampled-loop criterion
(``T / T_c``) and whether the warning fired.

    python benchmarks/sampling_study.py                  # the table of docs/gains.md
    python benchmarks/sampling_study.py --duration 2 --robots five_bar
"""

from __future__ import annotations

import argparse
import warnings

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np

import parallel_adaptive as pa
from parallel_adaptive.analysis.metrics import lyapunov
from parallel_adaptive.controllers.gains import sampling_margin
from parallel_adaptive.controllers.registry import PAPER_GAINS
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.experiments.reproduce import make_controller

RATES = (1000, 2000, 5000, 10000)  # [Hz]
GAIN_SETS = {"scale-free defaults": {}, "paper (k = β = 1)": dict(PAPER_GAINS)}


def study(robot_name: str, gains: dict, rate: int, duration: float) -> dict:
    """One run: the errors, V and the sampling margin."""
    truth = pa.load_robot(robot_name, parameters="actual")
    scenario = load_scenario(truth)
    controller, parametrization = make_controller("backstepping", truth, scenario, gains)
    period = 1.0 / rate
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pa.SamplingWarning)
        result = pa.simulate(truth, controller, scenario.reference, duration, dt=period, control_period=period,
                             q0=scenario.initial_configuration(truth), record_every=rate // 1000, progress=False)
    error = np.linalg.norm(result.error, axis=1)
    V = lyapunov(result, truth, parametrization)
    return {
        "status": result.status, "final": error[-1], "rms": float(np.sqrt(np.mean(error**2))),
        "V0": V[0], "VT": V[-1], "rise": max(float(np.max(np.diff(V))), 0.0) / V[0],
        "ratio": sampling_margin(controller.scaled, period).ratio,
        "warned": any(issubclass(w.category, pa.SamplingWarning) for w in caught),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time of each run [s] (default 5)")
    parser.add_argument("--robots", nargs="+", default=["five_bar", "stewart"])
    args = parser.parse_args()
    print(f"{args.duration:g} s of each robot's default set point; |e| in mm (m and rad mixed for the pose), "
          "V rise: the largest increase between samples 1 ms apart over V(0).\n")
    print("| robot | gains | control | final \\|e\\| [mm] | rms \\|e\\| [mm] | V(0) | V(T) | V rise / V(0) "
          "| T / T_c | warned |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for robot_name in args.robots:
        for label, gains in GAIN_SETS.items():
            for rate in RATES:
                row = study(robot_name, gains, rate, args.duration)
                status = "" if row["status"] == "completed" else f" ({row['status']})"
                print(f"| {robot_name} | {label} | {rate // 1000} kHz{status} | {1e3 * row['final']:.3g} | "
                      f"{1e3 * row['rms']:.3g} | {row['V0']:.4g} | {row['VT']:.4g} | {row['rise']:.2g} | "
                      f"{row['ratio']:.2g} | {'yes' if row['warned'] else 'no'} |", flush=True)


if __name__ == "__main__":
    main()
