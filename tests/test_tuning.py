"""The gain search: its cost, its moves, and that it runs through the campaign machinery.

* The cost is the stated sum of normalised integrals and torque variations, ∞ for a
  run that did not complete.
* On a synthetic cost with a known minimum (the campaigns replaced by a closed form),
  the pattern search reaches that minimum on the grid of its factors, never
  evaluates a point twice, and each move lowers the cost by at least the tolerance.
* One move on the five-bar (0.05 s runs, in this process): the measured values are the
  campaign rows' of the same labels.
"""

from __future__ import annotations

import math
import re

import pytest

from parallel_adaptive.exceptions import InvalidInputError
from parallel_adaptive.experiments import tuning
from parallel_adaptive.experiments.campaigns import run_campaign
from parallel_adaptive.experiments.tuning import Measured, TuningCost, label, measure, tune

REFERENCE = Measured({"setpoint": 2.0, "circle": 4.0}, {"setpoint": 0.5, "circle": 10.0}, True)


def test_the_cost_is_the_stated_sum():
    cost = TuningCost(REFERENCE, torque_weight=0.5)
    assert cost(REFERENCE) == pytest.approx(2 * (1 + 0.5))
    other = Measured({"setpoint": 1.0, "circle": 8.0}, {"setpoint": 1.0, "circle": 5.0}, True)
    assert cost(other) == pytest.approx(0.5 + 0.5 * 2.0 + 2.0 + 0.5 * 0.5)
    assert cost(Measured(other.integral_error, other.torque_variation, False)) == math.inf
    assert cost(Measured({"setpoint": math.nan, "circle": 1.0}, other.torque_variation, True)) == math.inf


def test_the_search_finds_the_minimum_of_a_known_cost(monkeypatch):
    """J = 4 + (log2 k1 − 1)² + (log2 k2 + 2)²: minimum at k1 = 2, k2 = 1/4, reachable with factors ½ and 2."""
    evaluated = []

    def fake_measure(points, scenarios, **_):
        out = []
        for _, gains in points:
            evaluated.append(label("backstepping", gains))
            excess = (math.log2(gains["k1"]) - 1) ** 2 + (math.log2(gains["k2"]) + 2) ** 2
            out.append(Measured({"setpoint": 2.0 * (1 + excess), "circle": 4.0}, dict(REFERENCE.torque_variation),
                                True))
        return out

    monkeypatch.setattr(tuning, "measure", fake_measure)
    result = tune("backstepping", {"k1": 1.0, "k2": 1.0}, TuningCost(REFERENCE), factors=(0.5, 2.0), max_moves=10)
    assert result.best == {"k1": 2.0, "k2": 0.25}
    assert result.cost == pytest.approx(4.0)
    assert result.start_cost == pytest.approx(4.0 + 1 + 4)
    assert len(evaluated) == len(set(evaluated)) == len(result.evaluations)
    costs = [result.start_cost] + [cost for *_, cost in result.moves]
    assert all(b < a * 0.99 for a, b in zip(costs, costs[1:], strict=False))
    assert [(name, factor) for name, factor, _ in result.moves].count(("k2", 0.5)) == 2


def test_bad_search_settings_are_refused():
    with pytest.raises(InvalidInputError, match=re.escape("the start gain k1 = 0.0 must be a positive number")):
        tune("backstepping", {"k1": 0.0}, TuningCost(REFERENCE))
    with pytest.raises(InvalidInputError, match="give at least one factor other than 1"):
        tune("backstepping", {"k1": 1.0}, TuningCost(REFERENCE), factors=(1.0,))


def test_measure_reads_the_campaign_rows():
    points = [("backstepping", {"k1": 1.0, "k2": 1.0, "beta1": 1.0, "beta2": 1.0}), ("adaptive-jacobian", {"kv": 2.0})]
    measured = measure(points, ["setpoint"], duration=0.05, executor="serial")
    labels = [label(kind, gains) for kind, gains in points]
    assert labels == ["backstepping:k1=1,k2=1,beta1=1,beta2=1", "adaptive-jacobian:kv=2"]
    rows = run_campaign("five_bar", 1, labels, "setpoint", around="actual", duration=0.05, executor="serial",
                        progress=False).rows
    for values, row in zip(measured, rows, strict=True):
        assert values.completed
        assert values.integral_error == {"setpoint": row["integral_error"]}
        assert values.torque_variation == {"setpoint": row["torque_variation_all"]}
