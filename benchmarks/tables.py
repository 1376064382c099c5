"""The Markdown tables of a ``benchmarks/run.py`` report, from the run or from its JSON.

Usage::

    python benchmarks/tables.py                          # benchmarks/results/run.json
    python benchmarks/tables.py benchmarks/results/run.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from profiling import format_profile

#: Row keys and labels of the main table, in order.
ROWS = {
    "fk": "FK, warm start",
    "P": "P",
    "Pdot_w": "Ṗ w",
    "J_T": "J_T",
    "forward_dynamics": "forward dynamics",
    "plant_step": "RK4 plant step, default (step_projected)",
    "plant_step_reduced": "RK4 plant step, reduced (step)",
    "plant_step_baumgarte": "RK4 step, constraintDynamics + Baumgarte",
    "Y1_own": "Y1, own model",
    "Y1_lifted_evaluated": "Y1 lifted base, given evaluation",
    "Y1_lifted": "Y1 lifted base, public call",
    "Y7": "Y7, public call",
    "step_backstepping": "step: backstepping",
    "step_adaptive_jacobian": "step: adaptive Jacobian",
    "step_computed_torque": "step: computed torque",
    "step_pd_gravity": "step: PD + gravity",
}


def format_load(values) -> str:
    return " ".join(f"{x:.2f}" for x in values)


def format_tables(report: dict) -> str:
    robots = report["robots"]
    names = list(robots)
    repeat = report["settings"]["repeat"]
    out = []
    header = "| quantity | " + " | ".join(names) + " |"
    rule = "|---|" + "---|" * len(names)

    def cell(timing, key="cpu", spread=True):
        if timing is None:
            return "–"
        if not spread:
            return f"{timing[f'{key}_median']:.1f}"
        return f"{timing[f'{key}_median']:.1f} ({timing[f'{key}_min']:.1f}–{timing[f'{key}_max']:.1f})"

    for key, title in (("cpu", "CPU time"), ("wall", "Wall time")):
        out.append(f"### {title} per call [µs], median {'(min–max) ' if key == 'cpu' else ''}over {repeat} runs\n")
        out.append(header)
        out.append(rule)
        out.append("| nv / active / constraints | " + " | ".join(
            f"{r['robot']['nv']} / {r['robot']['n_active']} / {r['robot']['n_constraints']}" for r in robots.values()
        ) + " |")
        for row, label in ROWS.items():
            out.append(f"| {label} | " + " | ".join(cell(robots[n]["timings"][row], key, key == "cpu")
                                                   for n in names) + " |")
        out.append("")

    out.append("### Optimised path against the straightforward one, timed in alternating runs: median ratio of "
               "CPU times (fast / straightforward median µs)\n")
    out.append("| comparison | fast | straightforward | " + " | ".join(names) + " | largest difference |")
    out.append("|---|---|---|" + "---|" * len(names) + "---|")
    # rows by label, in the order of their first appearance; "—" for a robot without the row
    by_label = [{c["label"]: c for c in robots[n]["comparisons"]} for n in names]
    labels = list(dict.fromkeys(label for table in by_label for label in table))
    for label in labels:
        comparisons = [table.get(label) for table in by_label]
        cells = ["—" if c is None else f"{c['ratio_cpu']:.1f}× ({c['fast_timing']['cpu_median']:.0f} / "
                 f"{c['straightforward_timing']['cpu_median']:.0f})" for c in comparisons]
        present = [c for c in comparisons if c is not None]
        difference = max(c["largest_difference"] for c in present)
        out.append(f"| {label} | {present[0]['fast']} | {present[0]['straightforward']} | "
                   + " | ".join(cells) + f" | {difference:.1e} |")
    out.append("")
    ratios = []
    for n, r in robots.items():
        comparison = r.get("default_against_baumgarte")
        if comparison is not None:
            ratios.append(f"{n} {comparison['ratio_cpu']:.2f}×")
    out.append(f"Default plant against the Baumgarte plant, time per step (default / Baumgarte, CPU, alternating "
               f"runs): {', '.join(ratios)}\n")

    out.append("### Share of the step inside Pinocchio calls: pin.* µs of the step's CPU median µs\n")
    out.append(header)
    out.append(rule)
    for key in next(iter(robots.values()))["pinocchio_share"]:
        cells = []
        for n in names:
            share = robots[n]["pinocchio_share"][key]
            cells.append(f"{100 * share['share']:.0f} % ({share['pinocchio_us']:.0f} of {share['step_us']:.0f})")
        out.append(f"| {ROWS[key]} | " + " | ".join(cells) + " |")
    out.append("")

    drift = report.get("drift")
    if drift is not None:
        out.append(f"### Five-bar, {drift['duration']:g} s zero-torque swing, RK4 at 1 ms\n")
        out.append("| plant | CPU per step [µs] | wall per step [µs] | max closure residual "
                   "| max velocity residual (A v) | max energy error [J] |")
        out.append("|---|---|---|---|---|---|")
        for p in drift["plants"]:
            out.append(f"| {p['plant']} | {p['cpu_per_step_us']:.0f} | {p['wall_per_step_us']:.0f} | "
                       f"{p['closure_residual']:.1e} | {p['velocity_residual']:.1e} | {p['energy_error']:.1e} |")
        out.append("")
    run = report.get("closed_loop_run")
    if run is not None:
        out.append(f"### {run['duration']:g} s closed-loop run ({run['robot']}, {run['scenario']}, "
                   f"{run['controller']}, 1 kHz control, RK4 plant at 1 ms)\n")
        runs = ", ".join(f"{t:.2f}" for t in run.get("cpu_runs_s", [run["cpu_s"]]))
        out.append(f"{run['status']}: {run['cpu_s']:.2f} s CPU, median of {run.get('repeat', 1)} runs ({runs}; "
                   f"real-time factor {run['real_time_factor_cpu']:.1f}), "
                   f"{run['wall_s']:.2f} s wall (real-time factor {run['real_time_factor_wall']:.1f}); "
                   f"{run['cpu_per_step_us']:.0f} µs CPU per step; final |e| = {run['final_error']:.1e}, "
                   f"closure residual ≤ {run['closure_residual']:.1e}\n")
    ratios = report.get("step_ratios")
    if ratios:
        out.append("### Steps against the five-bar's, timed in alternating runs in this run: median ratio of CPU "
                   "times (robot / five-bar median µs)\n")
        out.append("| robot | backstepping step | default RK4 plant step (1 ms) |")
        out.append("|---|---|---|")
        for name, r in ratios.items():
            plant = (f"{r['plant_ratio_cpu']:.2f}× ({r['plant_cpu_median']:.0f} / {r['five_bar_plant_cpu_median']:.0f})"
                     if "plant_ratio_cpu" in r else "—")
            out.append(f"| {name} | {r['ratio_cpu']:.2f}× ({r['cpu_median']:.0f} / {r['five_bar_cpu_median']:.0f}) "
                       f"| {plant} |")
        out.append("")
    targets = report.get("targets")
    if targets:
        out.append("### Targets (CPU medians unless said)\n")
        out.append("| target | limit | measured | met |")
        out.append("|---|---|---|---|")
        for t in targets:
            if t["unit"] == "":
                value = f"{t['value']:.1e}"
            else:
                value = f"{t['value']:.{2 if t['unit'] in ('×', 's') else 0}f} {t['unit']}"
            out.append(f"| {t['target']} | {t['limit']} | {value} | {'yes' if t['met'] else 'no'} |")
        out.append("")
    profiles = report.get("profile")
    if profiles:
        for label, result in profiles.items():
            out.append("### " + format_profile(f"five_bar {label}", result["profile"]))
            share = result["share"]
            out.append(f"\nWithout cProfile: {share['step_us']:.0f} µs CPU per call, {share['pinocchio_us']:.0f} µs "
                       f"({100 * share['share']:.0f} %) inside {share['pinocchio_calls']:g} pin.* calls\n")
    return "\n".join(out)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else Path(__file__).resolve().parent / "results" / "run.json"
    report = json.loads(path.read_text())
    env = report["environment"]
    print(f"{env['date']}, commit {(env['git']['commit'] or '?')[:7]}, {env['cpu_count']} CPUs, load average "
          f"{format_load(env['load_average_start'])} at the start, {format_load(env['load_average_end'])} at the end")
    if "speed_probe_start_us" in env:
        print(f"speed probe {env['speed_probe_start_us']:.1f} µs CPU at the start, "
              f"{env['speed_probe_end_us']:.1f} at the end")
    print()
    print(format_tables(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
