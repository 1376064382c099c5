"""The paper's claims as metrics and directions: the verdict on one pair, the paired test on many, the study's runs.

The paired test's p-value is checked against the exact Wilcoxon distribution: with n
differences all of one sign, p = 2 / 2ⁿ (two-sided).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from parallel_adaptive.analysis.metrics import compute_metrics
from parallel_adaptive.experiments.campaigns import make_spec, simulate_run
from parallel_adaptive.experiments.claims import (
    CLAIMS,
    GainSet,
    median_interval,
    metric_value,
    paired,
    run_study,
    study_run,
    verdict,
)

LESS = next(c for c in CLAIMS if c.key == "setpoint-torque")
MORE = next(c for c in CLAIMS if c.key == "circle-convergence")


def test_every_claim_names_a_metric_and_a_direction():
    assert len(CLAIMS) == 8 and {c.scenario for c in CLAIMS} == {"setpoint", "circle"}
    assert all(c.direction in ("less", "more") for c in CLAIMS)
    assert [c.key for c in CLAIMS if c.direction == "more"] == ["circle-convergence"]


@pytest.mark.parametrize(("backstepping", "contrast", "less", "more"), [
    (0.90, 1.0, "holds", "opposite"), (1.10, 1.0, "opposite", "holds"), (0.97, 1.0, "no difference", "no difference"),
    (math.inf, 1.0, "no difference", "no difference"),
])
def test_the_verdict_on_one_pair(backstepping, contrast, less, more):
    assert verdict(LESS, backstepping, contrast) == less
    assert verdict(MORE, backstepping, contrast) == more


def test_the_paired_test_on_many_draws():
    rng = np.random.default_rng(0)
    contrast = rng.uniform(1.0, 2.0, 10)
    result = paired(LESS, 0.9 * contrast, contrast)
    assert result.n == 10 and result.wins == 10 and result.verdict == "holds"
    assert result.median == pytest.approx(-0.1) and result.low == pytest.approx(-0.1) == result.high
    assert result.p_value == pytest.approx(2 / 2**10)
    assert paired(MORE, 0.9 * contrast, contrast).verdict == "opposite"
    small = paired(LESS, 0.99 * contrast, contrast)  # significant, but below the 5 % that counts
    assert small.p_value < 0.05 and small.verdict == "no significant difference"
    mixed = paired(LESS, contrast * np.where(np.arange(10) % 2, 0.8, 1.2), contrast)
    assert mixed.p_value > 0.05 and mixed.verdict == "no significant difference"
    nan = paired(LESS, [math.nan, 1.0], [1.0, 1.0])
    assert nan.n == 1 and math.isnan(nan.p_value)


def test_the_interval_of_the_median_is_the_sign_tests():
    """n = 10: P(B ≤ 1) = 11/1024 ≤ 0.025 < P(B ≤ 2) = 56/1024, so the interval is (x_(2), x_(9))."""
    values = np.arange(10.0)[::-1]
    assert median_interval(values) == (1.0, 8.0)
    assert all(math.isnan(v) for v in median_interval(np.arange(5.0)))  # P(B ≤ 0) = 1/32 > 0.025


def test_a_study_run_gives_the_metrics_of_its_campaign_run():
    spec = make_spec("five_bar", 1, ["backstepping", "adaptive-jacobian"], "circle", "start=0.05", duration=0.05,
                     around="actual")
    values = study_run(spec, 0, "adaptive-jacobian")
    row, result = simulate_run(spec, 0, "adaptive-jacobian")
    metrics = compute_metrics(result)
    assert values["status"] == "completed" and values["start_A"] == row["start_A"]
    for name in ("integral_error", "speed_variation", "rate_variation_all", "torque_variation_all"):
        assert values[name] == metric_value(metrics, name)


def test_the_study_pairs_the_draws():
    study = run_study([GainSet("paper", "backstepping", "adaptive-jacobian")], 2, scenarios=["setpoint"],
                      duration=0.05)
    assert len(study["rows"]) == 4 and set(study["claims"]["paper"]) == {c.key for c in CLAIMS}
    rows = {(r["run"], r["controller"]): r for r in study["rows"]}
    assert rows[(0, "backstepping")]["length_l11"] == rows[(0, "adaptive-jacobian")]["length_l11"]
    assert rows[(0, "backstepping")]["length_l11"] != rows[(1, "backstepping")]["length_l11"]
    assert study["claims"]["paper"]["setpoint-torque"]["n"] == 2
    assert study["claims"]["paper"]["circle-torque"]["n"] == 0  # no circle in this study
