"""Memory of a long closed-loop run against the size of its result arrays.

A 10-minute run of the five-bar's set point under backstepping (1 kHz control,
RK4 plant at 1 ms) is simulated in a fresh process for each way of keeping its
samples: in memory, decimated in memory (``record_every``), and streamed to disk
as the run goes (``stream_to``). Each process reports:

* the size of the result arrays it returns (``SimulationResult.nbytes``);
* the growth of its anonymous memory (``RssAnon`` in ``/proc/self/status``) from
  just before the run, sampled every 10 ms during the run by a thread and once
  after it, with the result still held;
* the growth of its peak resident set (``VmHWM``), which also counts the pages of
  the memory-mapped files a streamed run writes;
* the CPU time of the run.

    python benchmarks/memory.py                      # 600 s simulated, three ways (about 6 minutes)
    python benchmarks/memory.py --duration 60 --modes memory stream

Linux only (``/proc``). Figures in MB (10⁶ bytes).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)

MODES = {"memory": {"record_every": 1}, "decimated": {"record_every": 10}, "stream": {"record_every": 1}}


def _status(field: str) -> int:
    """A ``/proc/self/status`` field in bytes."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"/proc/self/status has no {field}")


def measure(mode: str, duration: float) -> dict:
    """One run in this process; call in a fresh process (peaks are per process)."""
    import run

    import parallel_adaptive as pa

    robot = pa.load_robot("five_bar")
    scenario, parametrization = run.scenario_parametrization(robot, "setpoint")
    q0 = scenario.initial_configuration(robot)
    options = dict(MODES[mode])

    def simulate(seconds, **extra):
        controller = pa.AdaptiveBackstepping(parametrization)
        return pa.simulate(robot, controller, scenario.reference, duration=seconds, dt=run.DT, q0=q0,
                           progress=False, **options, **extra)

    simulate(0.1)  # warm-up: imports, caches, first allocations
    anon_before, peak_before = _status("RssAnon"), _status("VmHWM")
    largest = [anon_before]
    done = threading.Event()

    def poll():  # a thread, so that the run takes its usual path (no on_sample)
        while not done.wait(0.01):
            largest[0] = max(largest[0], _status("RssAnon"))

    watcher = threading.Thread(target=poll, daemon=True)
    with tempfile.TemporaryDirectory() as directory:
        extra = {"stream_to": Path(directory) / "run.npz"} if mode == "stream" else {}
        watcher.start()
        start = time.process_time()
        result = simulate(duration, **extra)
        cpu = time.process_time() - start
        done.set()
        watcher.join()
        after = _status("RssAnon")
    return {
        "mode": mode, "duration_s": duration, "record_every": options["record_every"], "status": result.status,
        "records": len(result.t), "result_mb": result.nbytes / 1e6,
        "anon_during_mb": (largest[0] - anon_before) / 1e6, "anon_after_mb": (after - anon_before) / 1e6,
        "peak_rss_mb": (_status("VmHWM") - peak_before) / 1e6, "cpu_s": cpu,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="simulated seconds (default: 600)")
    parser.add_argument("--modes", nargs="+", choices=sorted(MODES), default=list(MODES))
    parser.add_argument("--one", choices=sorted(MODES), help=argparse.SUPPRESS)  # the child process
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(measure(args.one, args.duration)))
        return 0
    print(f"five_bar, setpoint, backstepping, {args.duration:g} s simulated at 1 kHz; MB, one fresh process each")
    print(f"{'mode':10s} {'records':>8s} {'result':>8s} {'anon, run':>10s} {'anon, after':>12s} {'peak RSS':>9s} "
          f"{'CPU':>7s}")
    for mode in args.modes:
        child = subprocess.run([sys.executable, __file__, "--one", mode, "--duration", str(args.duration)],
                               check=True, capture_output=True, text=True)
        row = json.loads(child.stdout.strip().splitlines()[-1])
        print(f"{mode:10s} {row['records']:8d} {row['result_mb']:8.1f} {row['anon_during_mb']:10.1f} "
              f"{row['anon_after_mb']:12.1f} {row['peak_rss_mb']:9.1f} {row['cpu_s']:6.1f}s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
