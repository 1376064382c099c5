"""Where the time of a per-step call goes: Pinocchio's share and a cProfile listing.

Pinocchio's functions are Boost.Python objects, which cProfile does not see: their
time is booked to whichever Python function called them. :class:`PinocchioProbe`
makes them visible. While it is active, the ``pin`` name of every
``parallel_adaptive`` module refers to a stand-in that forwards each
``pin.<function>`` call to Pinocchio through a small Python function of the same
name (its own code object, file ``<pinocchio>``), and times every call. Nothing of
Pinocchio itself is modified, and the modules get ``pin`` back on exit. Functions
that a module binds to another name (``f = pin.aba``) escape the probe.

Two measurements come out of it:

* :func:`pinocchio_share`: the time a call spends inside ``pin.*`` functions
  (argument conversion included), in µs and as a fraction of the call's CPU time:
  the floor a Python caller cannot go below without fewer or cheaper Pinocchio
  calls. Reads of ``pin.Data`` attributes (``data.oMf[i]``) count as Python time.
* :func:`profile`: a cProfile listing of the heaviest functions per call (own time,
  ``tottime``), Pinocchio functions listed under their own names. cProfile's
  overhead inflates the Python part, so its Pinocchio share is a lower bound.

Run alone, this script profiles the five-bar's backstepping step, plant steps and
measurement with only the API that every version of the library since the
controllers has, so that an older checkout can be profiled the same way (the
first controllers commit, 57e8919, imports ``Viewer`` and ``ViewerError`` in its
``__init__.py`` before they exist; drop those lines in the checkout)::

    python benchmarks/profiling.py --json benchmarks/results/profile_after.json
    git worktree add ../pa-before 57e8919
    sed -i '/Viewer/d' ../pa-before/parallel_adaptive/__init__.py
    PYTHONPATH=../pa-before python benchmarks/profiling.py --json benchmarks/results/profile_before.json
    git worktree remove --force ../pa-before
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import json
import os
import pstats
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)
import numpy as np
import pinocchio as pin

import parallel_adaptive as pa
from parallel_adaptive.simulation import ClosedLoopPlant

PINOCCHIO_FILE = "<pinocchio>"


def _forwarder(name: str, target, probe: PinocchioProbe | None):
    """A Python function named ``name`` that calls ``target`` (and, for probe, times each call)."""
    if probe is None:

        def call(*args, **kwargs):
            return target(*args, **kwargs)
    else:
        clock = time.perf_counter
        durations = probe.by_name.setdefault(name, [])
        append = durations.append

        def call(*args, **kwargs):
            start = clock()
            result = target(*args, **kwargs)
            append(clock() - start)
            return result

    code = call.__code__.replace(co_name=name, co_qualname=f"pin.{name}", co_filename=PINOCCHIO_FILE)
    return types.FunctionType(code, call.__globals__, name, None, call.__closure__)


class _PinocchioStandIn:
    """Forwards attribute reads to pinocchio, with its functions wrapped."""

    def __init__(self, probe: PinocchioProbe | None):
        self._probe = probe

    def __getattr__(self, name):
        """First read of a name: look it up in pinocchio and keep it (no second call)."""
        target = getattr(pin, name)
        if not isinstance(target, type) and callable(target):
            target = _forwarder(name, target, self._probe)
        # classes, enums and constants are kept as they are
        setattr(self, name, target)
        return target


class PinocchioProbe:
    """Context manager: Pinocchio calls of the library named (and, if ``timed``, timed).

    Attributes:
        by_name: ``{function: [duration of each call [s], ...]}`` since the last :meth:`clear`.
    """

    def __init__(self, timed: bool = True):
        self.by_name: dict[str, list] = {}
        self._stand_in = _PinocchioStandIn(self if timed else None)
        self._swapped = []

    def clear(self) -> None:
        for durations in self.by_name.values():
            durations.clear()

    def __enter__(self) -> PinocchioProbe:
        for name, module in list(sys.modules.items()):
            if (name == "parallel_adaptive" or name.startswith("parallel_adaptive.")) and getattr(
                module, "pin", None
            ) is pin:
                module.pin = self._stand_in
                self._swapped.append(module)
        return self

    def __exit__(self, *exc) -> None:
        for module in self._swapped:
            module.pin = pin
        self._swapped.clear()


def cpu_per_call(call, number: int, repeat: int = 5) -> float:
    """Median CPU time of ``call()`` over ``repeat`` runs of ``number`` calls [µs]."""
    call()
    runs = []
    for _ in range(repeat):
        start = time.process_time()
        for _ in range(number):
            call()
        runs.append((time.process_time() - start) / number * 1e6)
    return statistics.median(runs)


def pinocchio_share(call, number: int, step_us: float | None = None) -> dict:
    """Time of ``call()`` inside ``pin.*`` functions, against the call's CPU time.

    Each Pinocchio function's time per call is the median over its ``number`` ×
    (calls per step) calls, so that a wait for a core during a few calls does not
    count; the Pinocchio time per step is the sum over functions of calls per
    step times that median.

    Args:
        step_us: CPU time of one ``call()`` without the probe [µs]; measured here if None.

    Returns:
        ``pinocchio_us`` per call, ``step_us``, ``share`` (their ratio),
        ``pinocchio_calls`` per call and, by function, calls per call and median µs.
    """
    if step_us is None:
        step_us = cpu_per_call(call, number)
    gc_enabled = gc.isenabled()
    with PinocchioProbe() as probe:
        call()
        probe.clear()
        gc.disable()
        try:
            for _ in range(number):
                call()
        finally:
            if gc_enabled:
                gc.enable()
        functions = {
            name: {"calls": len(durations) / number, "median_us": statistics.median(durations) * 1e6}
            for name, durations in sorted(probe.by_name.items()) if durations
        }
    inside = sum(f["calls"] * f["median_us"] for f in functions.values())
    return {
        "share": inside / step_us,
        "pinocchio_us": inside,
        "step_us": step_us,
        "pinocchio_calls": sum(f["calls"] for f in functions.values()),
        "functions": functions,
    }


def _label(key) -> str:
    filename, line, name = key
    if filename == PINOCCHIO_FILE:
        return f"pin.{name}"
    if filename == "~":
        return name.strip("<>")
    path = Path(filename)
    if "parallel_adaptive" in path.parts:
        return f"{'/'.join(path.parts[path.parts.index('parallel_adaptive'):])}:{name}"
    if "numpy" in path.parts:
        return f"numpy/{path.name}:{name}"
    return f"{path.name}:{name}"


def profile(call, number: int, top: int = 12, chunks: int = 9) -> dict:
    """cProfile of ``number`` calls: own time per call of the heaviest functions [µs].

    The calls are profiled in ``chunks`` separate profiles and each function's own
    time is the median over them, so that a chunk in which the process was
    preempted (on a shared machine, the wait is booked to whichever function was
    running) does not decide the listing. The total is the sum of those medians.
    """
    per_chunk = max(1, number // chunks)
    own: dict = {}
    calls: dict = {}
    with PinocchioProbe(timed=False):
        call()
        for _ in range(chunks):
            profiler = cProfile.Profile()
            profiler.enable()
            for _ in range(per_chunk):
                call()
            profiler.disable()
            stats = pstats.Stats(profiler).stats
            for key, entry in stats.items():
                own.setdefault(key, []).append(entry[2] / per_chunk * 1e6)
                calls[key] = entry[1] / per_chunk
    median_own = {key: statistics.median(values + [0.0] * (chunks - len(values))) for key, values in own.items()}
    rows = sorted(median_own.items(), key=lambda item: -item[1])[:top]
    total = sum(median_own.values())
    inside = sum(value for key, value in median_own.items() if key[0] == PINOCCHIO_FILE)
    return {
        "total_us": total,
        "pinocchio_us": inside,
        "pinocchio_share": inside / total if total else 0.0,
        "calls_profiled": per_chunk * chunks,
        "functions": [{"function": _label(key), "calls": calls[key], "tottime_us": value} for key, value in rows],
    }


def format_profile(title: str, result: dict) -> str:
    lines = [
        f"{title}: {result['total_us']:.0f} µs per call under cProfile, "
        f"{result['pinocchio_us']:.0f} µs ({100 * result['pinocchio_share']:.0f} %) inside pin.*",
        "",
        "| function | calls | own time [µs] |",
        "|---|---|---|",
    ]
    for row in result["functions"]:
        lines.append(f"| `{row['function']}` | {row['calls']:g} | {row['tottime_us']:.1f} |")
    return "\n".join(lines)


# -- the five-bar's per-step calls, with the API common to every version -----------
def five_bar_calls() -> dict:
    """The backstepping step and the default plant step of the five-bar's set point.

    The state is the scenario's start (A = 100°, E = 60°) moving at
    ``v_a = (0.2, -0.1)`` rad/s; the controller's model has the nominal lengths
    with l11 and l21 uncertain (rods).
    """
    robot = pa.load_robot("five_bar")
    nominal = pa.load_robot("five_bar", "nominal")
    par = pa.LinearParametrization(nominal, ["l11", "l21"])
    reference = pa.SetPoint([0.1, 0.28])
    q = robot.forward_kinematics(np.radians([100.0, 60.0]))
    v_active = np.array([0.2, -0.1])
    plant = ClosedLoopPlant(robot)
    measurement = plant.measure(0.0, q, v_active)
    sample = reference.evaluate(0.0)
    controller = pa.AdaptiveBackstepping(par)
    controller.reset(robot, measurement, reference)
    tau = controller.compute(measurement, sample).tau
    calls = {"backstepping step": lambda: controller.compute(measurement, sample)}
    if hasattr(plant, "step_projected"):
        calls["plant step (default, step_projected)"] = lambda: plant.step_projected(
            q, v_active, tau, 1e-3, v=measurement.v
        )
    calls["plant step (reduced, step)"] = lambda: plant.step(q, v_active, tau, 1e-3)
    calls["measurement"] = lambda: plant.measure(0.0, q, v_active)
    return calls


def git_commit(path: Path) -> dict:
    """HEAD of the repository at path, and the tracked files modified in its work tree."""

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=path, capture_output=True, text=True, check=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout

    commit, subject = git("rev-parse", "HEAD"), git("log", "-1", "--format=%s")
    status = git("status", "--porcelain", "--untracked-files=no")
    modified = [line[3:] for line in status.splitlines() if line.strip()] if status is not None else []
    return {
        "commit": commit.strip() if commit else None,
        "subject": subject.strip() if subject else None,
        "dirty": bool(modified) if status is not None else None,
        "modified": modified,
    }


def profile_five_bar(number: int = 200, top: int = 12) -> dict:
    """Profile and Pinocchio share of each of :func:`five_bar_calls`."""
    results = {}
    for label, call in five_bar_calls().items():
        n = number if "reduced" not in label else max(1, number // 4)
        results[label] = {"profile": profile(call, n, top), "share": pinocchio_share(call, n)}
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=200, help="calls profiled per quantity (default: 200)")
    parser.add_argument("--top", type=int, default=12, help="functions listed (default: 12)")
    parser.add_argument("--json", type=Path, help="also write the results to this file")
    args = parser.parse_args(argv)
    package = Path(pa.__file__).resolve().parent.parent
    git = git_commit(package)
    print(f"parallel_adaptive at {git['commit'] and git['commit'][:7]} ({git['subject']}); "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs (shared machine)")
    results = profile_five_bar(args.number, args.top)
    for label, result in results.items():
        share = result["share"]
        print()
        print(format_profile(f"five_bar {label}", result["profile"]))
        print(f"\nwithout cProfile: {share['step_us']:.0f} µs CPU per call, {share['pinocchio_us']:.0f} µs "
              f"({100 * share['share']:.0f} %) inside {share['pinocchio_calls']:g} pin.* calls")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"benchmark": "profile", "git": git, "load_average": os.getloadavg(), "results": results}
        args.json.write_text(json.dumps(payload, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
