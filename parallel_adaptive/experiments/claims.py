"""The paper's claims about its comparison, each as a metric and a direction, tested on one run or on many.

Zou & Schueller (Section 4.2) claim, for the adaptive backstepping law against the
contrast of their ref. [7]: on the set point, a faster convergence of the error, a
more stable motion (less oscillation of the end-effector speed and the joint rates)
and much smoother torques; on the circle, a faster convergence *for the contrast*,
and again a more stable motion and a better control output. :data:`CLAIMS` states
each as a metric of :class:`~parallel_adaptive.Metrics` and the direction the paper
gives to ``backstepping / contrast − 1``.

* :func:`verdict` decides on one pair of runs: the claim *holds* when the relative
  difference has the paper's sign and is at least :data:`THRESHOLD` (5 %), is
  *opposite* when it has the other sign and that size, and is *no difference* otherwise.
* :func:`paired` decides on many pairs (the same drawn robot and start for both laws):
  the median relative difference must have that size and the Wilcoxon signed-rank
  test of the paired differences a two-sided p below :data:`SIGNIFICANCE`.
* :func:`run_study` draws the robots and starts through the campaign machinery
  (:func:`~parallel_adaptive.experiments.campaigns.simulate_run`: the same seeds and
  draws as a campaign of that spec) and runs both laws of each gain set on each draw:
  at the paper's and at the tuned gains, and with ẋ filtered from a noisy x.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Smallest relative difference that counts.
THRESHOLD = 0.05
#: Largest p-value of the paired test that counts.
SIGNIFICANCE = 0.05


@dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    Attributes:
        key: Short name.
        scenario: ``"setpoint"`` or ``"circle"``.
        text: The claim, close to the paper's words.
        metric: The :class:`~parallel_adaptive.Metrics` value compared (see :func:`metric_value`).
        direction: ``"less"``: the paper says backstepping's value is smaller; ``"more"``: larger.
        figures: The paper's figures it rests on.
    """

    key: str
    scenario: str
    text: str
    metric: str
    direction: str
    figures: str


CLAIMS = (
    Claim("setpoint-convergence", "setpoint", "the backstepping law's error converges to 0 faster",
          "integral_error", "less", "Fig. 5"),
    Claim("setpoint-speed", "setpoint", "less oscillation of the end-effector speed (more stable)",
          "speed_variation", "less", "Fig. 6"),
    Claim("setpoint-rates", "setpoint", "less oscillation of the joint rates (more stable)",
          "rate_variation_all", "less", "Figs. 9-10"),
    Claim("setpoint-torque", "setpoint", "much smoother torques", "torque_variation_all", "less", "Figs. 11-12"),
    Claim("circle-convergence", "circle", "the contrast's error converges to 0 faster",
          "integral_error", "more", "Fig. 14"),
    Claim("circle-speed", "circle", "less oscillation of the end-effector speed (more stable)",
          "speed_variation", "less", "Fig. 15"),
    Claim("circle-rates", "circle", "less oscillation of the joint rates (more stable)",
          "rate_variation_all", "less", "Figs. 18-19"),
    Claim("circle-torque", "circle", "a better control output (smoother torques)", "torque_variation_all", "less",
          "Figs. 20-21"),
)


def metric_value(metrics: Mapping[str, Any] | Any, name: str) -> float:
    """A metric of a run, from a :class:`~parallel_adaptive.Metrics` or its ``as_dict()``.

    ``rate_variation_all`` is the sum of the joints' rate variations; other names are fields.
    """
    get = metrics.get if isinstance(metrics, Mapping) else (lambda key: getattr(metrics, key))
    if name == "rate_variation_all":
        return float(np.sum(get("rate_variation")))
    return float(get(name))


def relative_difference(backstepping: float, contrast: float) -> float:
    """``backstepping / contrast − 1``; NaN when either is not finite or the contrast's is 0."""
    if not (math.isfinite(backstepping) and math.isfinite(contrast)) or contrast == 0:
        return math.nan
    return backstepping / contrast - 1.0


def _sign(claim: Claim) -> float:
    return -1.0 if claim.direction == "less" else 1.0


def verdict(claim: Claim, backstepping: float, contrast: float) -> str:
    """``"holds"``, ``"opposite"`` or ``"no difference"`` for one pair of runs (see the module)."""
    difference = relative_difference(backstepping, contrast)
    if math.isnan(difference) or abs(difference) < THRESHOLD:
        return "no difference"
    return "holds" if difference * _sign(claim) > 0 else "opposite"


@dataclass(frozen=True)
class Paired:
    """The paired comparison of one claim's metric over many draws.

    Attributes:
        n: Pairs with finite values.
        median: Median of ``backstepping / contrast − 1``.
        mean: Its mean.
        low, high: The distribution-free 95 % confidence interval of the median (order
            statistics of the binomial sign test; NaN for fewer than 6 pairs).
        wins: Pairs in which the difference has the paper's sign.
        p_value: Two-sided p of the Wilcoxon signed-rank test of the paired differences (NaN for n < 2,
            1 when every difference is 0).
        verdict: ``"holds"``, ``"opposite"`` or ``"no significant difference"``.
    """

    n: int
    median: float
    mean: float
    low: float
    high: float
    wins: int
    p_value: float
    verdict: str

    def as_dict(self) -> dict[str, Any]:
        """Plain values, for JSON."""
        return dict(self.__dict__)


def paired(claim: Claim, backstepping: Iterable[float], contrast: Iterable[float]) -> Paired:
    """Test a claim on paired values of its metric (the same draw in each position)."""
    from scipy import stats

    a, b = np.asarray(list(backstepping), dtype=float), np.asarray(list(contrast), dtype=float)
    keep = np.isfinite(a) & np.isfinite(b) & (b != 0)
    a, b = a[keep], b[keep]
    relative = a / b - 1.0
    n = int(relative.size)
    if n == 0:
        return Paired(0, math.nan, math.nan, math.nan, math.nan, 0, math.nan, "no significant difference")
    mean = float(np.mean(relative))
    differences = a - b
    if n > 1:
        p_value = 1.0 if not np.any(differences) else float(stats.wilcoxon(differences).pvalue)
    else:
        p_value = math.nan
    low, high = median_interval(relative)
    median = float(np.median(relative))
    wins = int(np.sum(relative * _sign(claim) > 0))
    significant = p_value < SIGNIFICANCE and abs(median) >= THRESHOLD
    outcome = "no significant difference"
    if significant:
        outcome = "holds" if median * _sign(claim) > 0 else "opposite"
    return Paired(n, median, mean, low, high, wins, p_value, outcome)


def median_interval(values: Iterable[float], level: float = 0.95) -> tuple[float, float]:
    """Distribution-free confidence interval of the median: ``(x_(L), x_(n−L+1))``.

    ``L`` is the largest rank with ``P(B ≤ L − 1) ≤ (1 − level)/2`` for ``B ~ Bin(n, ½)``;
    ``(nan, nan)`` when no rank qualifies (fewer than 6 values at 95 %).
    """
    from scipy import stats

    ordered = np.sort(np.asarray(list(values), dtype=float))
    n = ordered.size
    tail = 0.5 * (1.0 - level)
    ranks = [rank for rank in range(1, n // 2 + 1) if stats.binom.cdf(rank - 1, n, 0.5) <= tail]
    if not ranks:
        return math.nan, math.nan
    rank = max(ranks)
    return float(ordered[rank - 1]), float(ordered[n - rank])


# -- the study -------------------------------------------------------------------------------
def study_run(spec: Any, run_id: int, label: str) -> dict[str, Any]:
    """One run of the study: the campaign row of ``simulate_run`` and the claims' metrics (module-level, picklable)."""
    from ..analysis.metrics import compute_metrics
    from .campaigns.runner import simulate_run

    row, result = simulate_run(spec, run_id, label)
    values = {"run": run_id, "controller": label, "status": row["status"], "reason": row["reason"],
              **{k: v for k, v in row.items() if k.startswith(("length_", "mass_", "start_"))}}
    if result is not None:
        metrics = compute_metrics(result)
        values.update({name: metric_value(metrics, name) for name in
                       ("integral_error", "settling_time", "speed_variation", "rate_variation_all",
                        "torque_variation_all", "rms_error_final", "peak_torque_all")})
    return values


@dataclass(frozen=True)
class GainSet:
    """The gains of both laws in one comparison: labels of campaign controllers, and the measurement noise.

    Attributes:
        name: The comparison's name.
        backstepping: Campaign label of the backstepping law (``backstepping:k1=1,...``).
        contrast: Campaign label of the contrast.
        noise: Measurement noise of both (campaign syntax, ``"x=1e-5"``), or None.
    """

    name: str
    backstepping: str
    contrast: str
    noise: str | None = None


def run_study(gain_sets: Iterable[GainSet], runs: int, *, robot: str = "five_bar",
              scenarios: Iterable[str] = ("setpoint", "circle"), perturb: str = "lengths=0.05,masses=0.1,start=0.05",
              around: str = "actual", seed: int = 0, duration: float | None = None, executor: cf.Executor | None = None,
              log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Both laws of each gain set on ``runs`` draws of each scenario, and the claims tested on the pairs.

    Args:
        gain_sets: The comparisons (campaign labels of both laws).
        runs: Draws per scenario.
        robot: Robot name.
        scenarios: Scenarios of its sidecar.
        perturb: What each draw perturbs (campaign syntax; ``start`` shifts the start).
        around: The parameter set the draws centre on (the paper's plant).
        seed: The campaign seed.
        duration: Simulated time [s]; each scenario's own if None.
        executor: Where to run (in this process if None).
        log: Called with one line per scenario.

    Returns:
        ``{"settings", "rows", "claims"}``: the study's settings, every run's values, and
        per gain set and claim the :class:`Paired` test (as dicts).
    """
    from .campaigns.spec import make_spec

    gain_sets = list(gain_sets)
    rows: list[dict[str, Any]] = []
    for noise in dict.fromkeys(g.noise for g in gain_sets):
        labels = list(dict.fromkeys(label for g in gain_sets if g.noise == noise
                                    for label in (g.backstepping, g.contrast)))
        for scenario in scenarios:
            spec = make_spec(robot, runs, labels, scenario, perturb, noise, None, None, duration, seed, around)
            tasks = [(spec, run_id, label) for run_id in range(runs) for label in labels]
            if executor is None:
                done = [study_run(*task) for task in tasks]
            else:
                done = list(executor.map(study_run, *zip(*tasks, strict=True)))
            for values in done:
                values["scenario"], values["noise"] = scenario, noise
            rows += done
            if log is not None:
                failed = sum(values["status"] != "completed" for values in done)
                log(f"{scenario}, noise {noise or 'none'}: {len(done)} runs, {failed} did not complete")
    settings = {"robot": robot, "scenarios": list(scenarios), "runs": runs, "perturb": perturb, "around": around,
                "seed": seed, "duration": duration, "threshold": THRESHOLD, "significance": SIGNIFICANCE,
                "gain_sets": [g.__dict__ for g in gain_sets]}
    return {"settings": settings, "rows": rows, "claims": claim_tests(rows, gain_sets)}


def claim_tests(rows: list[dict[str, Any]], gain_sets: Iterable[GainSet]) -> dict[str, dict[str, Any]]:
    """Per gain set and claim, the :class:`Paired` test (as a dict) of the study's rows.

    Args:
        rows: The rows of :func:`run_study` (``scenario``, ``controller``, ``noise``, ``run``,
            ``status`` and the claims' metrics).
        gain_sets: The comparisons.
    """
    claims: dict[str, dict[str, Any]] = {}
    for gains in gain_sets:
        claims[gains.name] = {}
        for claim in CLAIMS:
            def values(label: str, claim: Claim = claim, noise: str | None = gains.noise) -> list[float]:
                mine = sorted((r for r in rows if r["scenario"] == claim.scenario and r["controller"] == label
                               and r["noise"] == noise), key=lambda r: r["run"])
                return [r.get(claim.metric, math.nan) if r["status"] == "completed" else math.nan for r in mine]

            claims[gains.name][claim.key] = paired(claim, values(gains.backstepping), values(gains.contrast)).as_dict()
    return claims
