"""Timing of the closed-loop kinematics of every robot in robots/.

For each robot folder holding a YAML sidecar, this script times three calls of a
:class:`~parallel_adaptive.ParallelRobot`:

* ``forward_kinematics`` from a warm start: the active coordinates follow a small
  closed path around the default configuration (a step of about 6 mrad or 0.3 mm
  per call), and each call starts Newton from the previous solution, as a
  simulation or a controller does;
* ``dependency_matrix`` (``P``) at the configurations of that path;
* ``task_jacobian`` (``J_T``) at the same configurations (robots with an
  end-effector only).

Each measurement is ``--repeat`` runs of ``--number`` calls timed with
``time.perf_counter`` (garbage collection off), after one untimed warm-up run; the
table gives the median, min and max over the runs of the time per call [µs].

Usage::

    python benchmarks/kinematics.py
    python benchmarks/kinematics.py --number 500 --repeat 7 --json benchmarks/results/kinematics.json
    python benchmarks/kinematics.py --robots five_bar
"""

from __future__ import annotations

import argparse
import datetime
import gc
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np
import pinocchio as pin

import parallel_adaptive as pa

ROOT = Path(__file__).resolve().parent.parent
ROBOTS_DIR = ROOT / "robots"

#: Amplitude of the path of the active coordinates around the default configuration.
REVOLUTE_AMPLITUDE = 0.05  # [rad]
PRISMATIC_AMPLITUDE = 0.0025  # [m]
#: Points on the closed path; consecutive points are ~2π/PATH_POINTS × amplitude apart.
PATH_POINTS = 50


@dataclass(frozen=True)
class Timing:
    """Time per call over the repeated runs [µs]."""

    median: float
    min: float
    max: float
    runs: list[float]


@dataclass(frozen=True)
class RobotTimings:
    """Timings of one robot; ``None`` where a quantity does not apply."""

    robot: str
    nv: int
    n_active: int
    n_constraints: int
    task_dim: int
    forward_kinematics: Timing
    dependency_matrix: Timing
    task_jacobian: Timing | None


def discover_robots(robots_dir: Path = ROBOTS_DIR) -> list[str]:
    """Names of the folders of robots/ that hold a YAML sidecar, sorted."""
    return sorted(
        p.name for p in robots_dir.iterdir() if p.is_dir() and (any(p.glob("*.yaml")) or any(p.glob("*.yml")))
    )


def active_path(robot: pa.ParallelRobot, q0: np.ndarray) -> np.ndarray:
    """Active coordinates on a small closed path around those of ``q0`` (PATH_POINTS, n_active).

    Each coordinate follows a sine of its own phase, so that all of them move.
    """
    model = robot.model
    amplitudes = np.array(
        [
            PRISMATIC_AMPLITUDE
            if model.joints[model.getJointId(name)].shortname().startswith("JointModelP")
            else REVOLUTE_AMPLITUDE
            for name in robot.active_joints
        ]
    )
    angles = 2.0 * np.pi * np.arange(PATH_POINTS) / PATH_POINTS
    phases = 2.0 * np.pi * np.arange(robot.n_active) / max(robot.n_active, 1)
    return q0[robot.idx_q_active] + amplitudes * np.sin(angles[:, None] + phases[None, :])


def time_runs(run, number: int, repeat: int) -> Timing:
    """Time ``run(number)`` ``repeat`` times after one warm-up run; time per call [µs]."""
    run(number)
    per_call = []
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            start = time.perf_counter()
            run(number)
            per_call.append((time.perf_counter() - start) / number * 1e6)
    finally:
        if enabled:
            gc.enable()
    return Timing(median=statistics.median(per_call), min=min(per_call), max=max(per_call), runs=per_call)


def benchmark_robot(name: str, number: int, repeat: int) -> RobotTimings:
    """Time FK (warm start), P and J_T of robots/<name>."""
    robot = pa.load_robot(ROBOTS_DIR / name)
    q0 = robot.default_configuration()
    path = active_path(robot, q0)

    # the assembled configurations along the path, each from the previous one
    configurations = []
    q = q0
    for qa in path:
        q = robot.forward_kinematics(qa, q)
        configurations.append(q)
    state = {"q": configurations[-1], "k": 0}

    def forward(count: int) -> None:
        q, k = state["q"], state["k"]
        for _ in range(count):
            k = (k + 1) % PATH_POINTS
            q = robot.forward_kinematics(path[k], q)
        state["q"], state["k"] = q, k

    def cycle(function):
        def run(count: int) -> None:
            for i in range(count):
                function(configurations[i % PATH_POINTS])

        return run

    fk = time_runs(forward, number, repeat)
    dependency = time_runs(cycle(robot.dependency_matrix), number, repeat)
    task = time_runs(cycle(robot.task_jacobian), number, repeat) if robot.task_dim else None
    return RobotTimings(
        robot=name,
        nv=robot.nv,
        n_active=robot.n_active,
        n_constraints=robot.n_constraints,
        task_dim=robot.task_dim,
        forward_kinematics=fk,
        dependency_matrix=dependency,
        task_jacobian=task,
    )


def _cell(timing: Timing | None) -> str:
    if timing is None:
        return "-"
    return f"{timing.median:.1f} ({timing.min:.1f}–{timing.max:.1f})"


def format_table(results: list[RobotTimings], failures: dict[str, str]) -> str:
    """A Markdown table: median (min–max) time per call [µs]."""
    lines = [
        "| robot | nv | active | constraints | FK, warm start [µs] | P [µs] | J_T [µs] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.robot} | {r.nv} | {r.n_active} | {r.n_constraints} | {_cell(r.forward_kinematics)} | "
            f"{_cell(r.dependency_matrix)} | {_cell(r.task_jacobian)} |"
        )
    for name, message in failures.items():
        lines.append(f"| {name} | not timed: {message} | | | | | |")
    return "\n".join(lines)


def _git_commit() -> dict:
    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip()

    status = git("status", "--porcelain")
    return {"commit": git("rev-parse", "HEAD"), "dirty": bool(status) if status is not None else None}


def environment() -> dict:
    """The machine and the versions the timings were taken with."""
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "parallel_adaptive": pa.__version__,
        # the timed code is this checkout's (see checkout.py), not an installed copy
        "imported_from_checkout": Path(pa.__file__).resolve().is_relative_to(ROOT),
        "git": _git_commit(),
    }


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=500, help="calls per run (default: 500)")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs per measurement (default: 7)")
    parser.add_argument("--robots", nargs="+", metavar="NAME", help="robots to time (default: every folder of robots/)")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the results and the environment as JSON")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.number < 1 or args.repeat < 1:
        print("error: --number and --repeat must be positive", file=sys.stderr)
        return 2
    names = args.robots or discover_robots()
    results, failures = [], {}
    for name in names:
        try:
            results.append(benchmark_robot(name, args.number, args.repeat))
        except (pa.ParallelAdaptiveError, OSError) as error:
            failures[name] = str(error).splitlines()[0]
    env = environment()
    print(
        f"Median (min–max) over {args.repeat} runs of {args.number} calls, time per call in µs; "
        f"{env['platform']}, {env['cpu_count']} CPUs, Python {env['python']}, "
        f"Pinocchio {env['pinocchio']}, NumPy {env['numpy']}"
    )
    print()
    print(format_table(results, failures))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "benchmark": "kinematics",
            "settings": {
                "number": args.number,
                "repeat": args.repeat,
                "path_points": PATH_POINTS,
                "revolute_amplitude_rad": REVOLUTE_AMPLITUDE,
                "prismatic_amplitude_m": PRISMATIC_AMPLITUDE,
                "unit": "microseconds per call",
            },
            "environment": env,
            "results": [asdict(r) for r in results],
            "failures": failures,
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 1 if failures and not results else 0


if __name__ == "__main__":
    sys.exit(main())
