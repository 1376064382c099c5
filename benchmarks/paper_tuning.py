"""Tune both laws of the paper's comparison by one procedure: the gain search of docs/results.md.

The adaptive backstepping law (k1, k2, β1, β2, from the paper's 1, 1, 1, 1) and the
adaptive Jacobian contrast (α, K_p, K_v, K, L_d, L_k, from the class defaults 1, 1,
0.5, 1, 1, 1) are each tuned by the pattern search of
``parallel_adaptive.experiments.tuning`` on the cost

    J = Σ_{setpoint, circle} [ ∫|e|dt / ∫|e|dt° + w · TV(τ) / TV(τ)° ],   w = 1,

``°`` the backstepping law at the paper's gains, on the paper's plant (set
``actual``), 20 s per scenario. Writes the searches (every point evaluated, the
moves, the gains found) as JSON; ``parallel_adaptive.experiments.paper.TUNED_GAINS``
holds the gains found, and a test checks that they are the file's.

    python benchmarks/paper_tuning.py --out docs/results/tuning.json     # about 30 min on 2 cores
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import time
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)

from parallel_adaptive.controllers.registry import PAPER_GAINS
from parallel_adaptive.experiments.paper import PAPER_ROBOT, PAPER_SCENARIOS, TUNING_TORQUE_WEIGHT
from parallel_adaptive.experiments.tuning import FACTORS, TuningCost, measure, tune

CONTRAST_START = {"alpha": 1.0, "kp": 1.0, "kv": 0.5, "k": 1.0, "ld": 1.0, "lk": 1.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="JSON file to write")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-moves", type=int, default=8)
    parser.add_argument("--duration", type=float, default=None, help="simulated time per run [s] (default 20)")
    args = parser.parse_args()
    start = time.perf_counter()
    with cf.ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        settings = dict(robot=PAPER_ROBOT, duration=args.duration, executor=pool)
        (reference,) = measure([("backstepping", PAPER_GAINS)], PAPER_SCENARIOS, **settings)
        cost = TuningCost(reference, TUNING_TORQUE_WEIGHT)
        searches = [tune(kind, gains, cost, max_moves=args.max_moves, log=print, **settings)
                    for kind, gains in (("backstepping", PAPER_GAINS), ("adaptive-jacobian", CONTRAST_START))]
    output = {
        "cost": {"scenarios": list(PAPER_SCENARIOS), "torque_weight": TUNING_TORQUE_WEIGHT,
                 "reference": {"integral_error": reference.integral_error,
                               "torque_variation": reference.torque_variation}},
        "factors": list(FACTORS), "max_moves": args.max_moves, "tolerance": 0.01,
        "duration": args.duration or 20.0,
        "searches": {search.kind: search.as_dict() for search in searches},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(output, indent=1) + "\n")
    for search in searches:
        print(f"{search.kind}: J {search.start_cost:.4f} -> {search.cost:.4f} with {search.best} "
              f"({len(search.evaluations)} points)")
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
