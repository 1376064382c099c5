"""The paper's claims on many drawn robots and starts, at the paper's and at the tuned gains: paired statistics.

Each draw perturbs the paper's plant (set ``actual``): every length by up to ±5 %, every
link mass by up to ±10 %, and each active start coordinate by up to ±0.05 rad (the
circle then starts off its reference); the controllers keep the ``nominal`` model.
Both laws run on the same draws (the campaign machinery's seeds), at the paper's gains
(backstepping k = β = 1, the contrast's defaults with K_v = 0.5) and at the gains of
``benchmarks/paper_tuning.py`` (``parallel_adaptive.experiments.paper.TUNED_GAINS``), and
at the paper's gains with ẋ filtered (τ = 5 ms) from an x measured with 10 µm of noise.
Each claim of ``parallel_adaptive.experiments.claims`` is tested on the pairs
(median relative difference, 95 % interval of the mean, Wilcoxon signed-rank p).

    python benchmarks/paper_claims.py --out docs/results/claims.json     # ~10 min on 2 cores
    python benchmarks/paper_claims.py --out docs/results/claims.json --retest   # the tests again, same runs
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing
import time
from pathlib import Path

import checkout  # noqa: F401  (this checkout's parallel_adaptive)

from parallel_adaptive.controllers.measurement import DEFAULT_TIME_CONSTANT
from parallel_adaptive.controllers.registry import PAPER_GAINS
from parallel_adaptive.experiments.claims import CLAIMS, GainSet, claim_tests, run_study
from parallel_adaptive.experiments.paper import PAPER_ROBOT, PAPER_SCENARIOS, TUNED_GAINS
from parallel_adaptive.experiments.tuning import label
from parallel_adaptive.experiments.variants import X_NOISE


def gain_sets() -> list[GainSet]:
    """The paper's gains, the tuned ones when there are some, and the paper's with ẋ filtered from a noisy x."""
    sets = [GainSet("paper", label("backstepping", PAPER_GAINS), "adaptive-jacobian")]
    if TUNED_GAINS:
        sets.append(GainSet("tuned", label("backstepping", TUNED_GAINS["backstepping"]),
                            label("adaptive-jacobian", TUNED_GAINS["adaptive-jacobian"])))
    filtered = {"velocity_filter": DEFAULT_TIME_CONSTANT}
    sets.append(GainSet("paper, ẋ filtered, x noisy", label("backstepping", {**PAPER_GAINS, **filtered}),
                        label("adaptive-jacobian", filtered), noise=f"x={X_NOISE:g}"))
    return sets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="JSON file to write")
    parser.add_argument("--runs", type=int, default=20, help="draws per scenario")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="simulated time per run [s] (default 20)")
    parser.add_argument("--retest", action="store_true", help="test the claims again on the runs of --out")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.retest:
        study = json.loads(args.out.read_text())
        study["claims"] = claim_tests(study["rows"], [GainSet(**g) for g in study["settings"]["gain_sets"]])
    else:
        with cf.ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            study = run_study(gain_sets(), args.runs, robot=PAPER_ROBOT, scenarios=PAPER_SCENARIOS, seed=args.seed,
                              duration=args.duration, executor=pool, log=print)
        study["settings"]["tuned_gains"] = TUNED_GAINS
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(study, indent=1) + "\n")
    for name, claims in study["claims"].items():
        for claim in CLAIMS:
            result = claims[claim.key]
            print(f"{name:6s} {claim.key:22s} median {100 * result['median']:+7.1f} %  p = {result['p_value']:.3g}  "
                  f"wins {result['wins']}/{result['n']}  {result['verdict']}")
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
