"""Campaigns that shift the scenario's start (``--perturb start=W``) or filter the measured ẋ.

Each active start coordinate moves by ``W u`` (``u ~ U(−1, 1)``, absolute rad or m),
drawn from its own stream, so a campaign without the shift draws every other
value as before; the run starts at the shifted coordinates (read back from its
recorded q), in the scenario's assembly mode. A controller option
``velocity_filter=T`` wraps the controller in FilteredTaskVelocity.
"""

from __future__ import annotations

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.experiments import campaigns
from parallel_adaptive.experiments.campaigns import CampaignSpecError, make_spec, run_seed, simulate_run
from parallel_adaptive.experiments.campaigns.runner import draw_columns

DURATION = 0.02  # [s]


def test_the_start_shift_has_its_own_stream_and_width():
    plain = make_spec("five_bar", 1, perturb="lengths=0.05,masses=0.1", duration=DURATION)
    shifted = make_spec("five_bar", 1, perturb="lengths=0.05,masses=0.1,start=0.1", duration=DURATION)
    assert str(shifted.perturb) == "lengths=0.05,masses=0.1,start=0.1" and str(plain.perturb) == \
        "lengths=0.05,masses=0.1"
    base = pa.load_robot("five_bar", parameters="nominal")
    shifts = []
    for run_id in range(20):
        a, b = (campaigns.draw_run(spec, base, run_seed(0, run_id)) for spec in (plain, shifted))
        assert a.lengths == b.lengths and a.masses == b.masses and a.noise_seed == b.noise_seed
        assert a.start is None and set(b.start) == {"A", "E"}
        shifts += list(b.start.values())
    assert max(abs(s) for s in shifts) <= 0.1 and np.std(shifts) > 0.02
    assert draw_columns(shifted, base)[-2:] == ["start_A", "start_E"]
    assert "start_A" not in draw_columns(plain, base)


@pytest.mark.parametrize("scenario", ["setpoint", "circle"])
def test_a_run_starts_at_the_shifted_coordinates(scenario):
    spec = make_spec("five_bar", 1, ["backstepping"], scenario=scenario, perturb="start=0.08", duration=DURATION,
                     around="actual")
    row, result = simulate_run(spec, 0, "backstepping")
    assert row["status"] == "completed", row["reason"]
    truth = pa.load_robot("five_bar", parameters="actual")
    start = load_scenario(truth, scenario).initial_configuration(truth)
    q0 = result.q[0]
    np.testing.assert_allclose(q0[truth.idx_q_active] - start[truth.idx_q_active],
                               [row["start_A"], row["start_E"]], atol=1e-12)
    assert np.abs(truth.constraint_residual(q0)).max() < 1e-10
    # the same assembly mode: the passive coordinates stay near the unshifted start's
    assert np.abs(q0 - start).max() < 0.5


def test_a_start_width_out_of_range_is_refused():
    with pytest.raises(CampaignSpecError, match="start must be a number >= 0 and < 1, got '2'"):
        make_spec("five_bar", 1, perturb="start=2")


def test_a_controller_can_get_a_filtered_velocity():
    label = "adaptive-jacobian:velocity_filter=0.004"
    spec = make_spec("five_bar", 1, [label], perturb=None, noise="x=1e-5", duration=DURATION)
    row, result = simulate_run(spec, 0, label)
    assert row["status"] == "completed", row["reason"]
    assert result.meta["controller_settings"]["measurement"] == {"x_dot": "filtered", "time_constant": 0.004}
    assert "x_dot_filtered" in result.signals
    with pytest.raises(CampaignSpecError, match="velocity_filter must be a number > 0, got '0'"):
        make_spec("five_bar", 1, ["backstepping:velocity_filter=0"])
