"""reproduce with the paper's variants, at a short duration: what it writes, what it prints, and the page from it.

* Every variant runs once per scenario; metrics.json names each run's group and
  variant; metrics.md holds one table per group; the study figures are written.
* The tables the command prints with --markdown are, unchanged, in the page that
  --doc writes from the same run.
* The new options are checked before any run.
* A variant names a known measurement; run_variant applies the filter and the noise.
"""

from __future__ import annotations

import json
import re

import pytest

import parallel_adaptive as pa
from parallel_adaptive.cli import main
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.experiments import reproduce as reproduce_module
from parallel_adaptive.experiments.reproduce import run_variant
from parallel_adaptive.experiments.variants import GROUPS, Variant, paper_variants

DURATION = "0.05"


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reproduce")
    out, doc = folder / "results", folder / "docs" / "results.md"
    code = main(["reproduce", "--duration", DURATION, "--out", str(out), "--markdown", "--doc", str(doc)])
    return code, out, doc


def test_every_variant_runs_on_both_scenarios(reproduced, capsys):
    code, out, _ = reproduced
    assert code == 0
    rows = json.loads((out / "metrics.json").read_text())
    labels = [v.label for v in paper_variants()]
    assert [(r["scenario"], r["controller"]) for r in rows] == [(s, label) for s in ("setpoint", "circle")
                                                                 for label in labels]
    assert {r["group"] for r in rows} <= set(GROUPS)
    paper = next(r for r in rows if r["controller"] == "backstepping-paper-theta1")
    assert paper["adapted"] and len(paper["theta1_error"]) == 14
    filtered = next(r for r in rows if r["controller"] == "adaptive-jacobian-filtered-noisy-x")
    assert filtered["measurement"] == "filtered" and filtered["x_noise"] == 1e-5
    headers = re.findall(r"^### (\w+)$", (out / "metrics.md").read_text(), re.M)
    assert headers == [g for g in GROUPS if any(r["group"] == g for r in rows)]
    for name in ("setpoint_difference", "circle_singularity_margin", "setpoint_estimates", "circle_lyapunov",
                 "kv_sweep", "measurement_torque_variation", "fig04_setpoint_path", "fig21_circle_torque_E"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG", name
    assert (out / "setpoint_backstepping.npz").is_file() and not (out / "setpoint_adaptive-jacobian-kv1.npz").exists()
    details = json.loads((out / "details.json").read_text())
    assert details["wall_time"]["count"] == len(rows)
    assert details["adapted"]["n_adapted"] == 14 and details["adapted"]["rank"] == 12


def test_the_printed_tables_are_in_the_page(reproduced, capsys):
    _, out, doc = reproduced
    page = doc.read_text()
    tables = (out / "metrics.md").read_text().split("### ")[1:]
    assert tables
    for table in tables:
        body = table.split("\n", 1)[1].strip()
        assert body in page
    assert (doc.parent / "results" / "metrics.json").read_text() == (out / "metrics.json").read_text()
    for name in re.findall(r"\(images/results/([\w.\-]+\.png)\)", page):
        assert (doc.parent / "images" / "results" / name).is_file()


@pytest.mark.parametrize(("argv", "message"), [
    (["--x-noise", "-1"], "error: --x-noise must be a standard deviation >= 0 [m], got -1.0\n"),
    (["--time-constant", "-0.1"], "error: --time-constant must be a number of seconds >= 0, got -0.1\n"),
])
def test_bad_options_are_refused_before_any_run(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(reproduce_module, "run_variant", lambda *a, **k: pytest.fail("a run started"))
    assert main(["reproduce", "--out", str(tmp_path / "out"), *argv]) == 2
    assert capsys.readouterr().err == message


def test_a_doc_that_cannot_be_written_is_refused_before_any_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(reproduce_module, "run_variant", lambda *a, **k: pytest.fail("a run started"))
    (tmp_path / "results.md").mkdir()
    assert main(["reproduce", "--out", str(tmp_path / "out"), "--doc", str(tmp_path / "results.md")]) == 2
    assert "error: --doc" in capsys.readouterr().err


def test_save_runs_names_a_group(tmp_path):
    with pytest.raises(pa.InvalidInputError, match=re.escape("save_runs must be one of: all, none, comparison, "
                                                             "measurement, kv, tuned, long; got 'some'")):
        reproduce_module.reproduce(tmp_path, save_runs="some")


def test_a_variant_names_a_known_measurement():
    with pytest.raises(pa.InvalidInputError, match=re.escape("measurement 'exact' of variant 'x' is not one of: "
                                                             "ideal, filtered")):
        Variant("x", "backstepping", measurement="exact")


def test_run_variant_filters_and_adds_noise():
    truth = pa.load_robot("five_bar", "actual")
    scenario = load_scenario(truth, "setpoint")
    variant = Variant("f", "adaptive-jacobian", measurement="filtered", time_constant=0.002, x_noise=1e-5)
    item = run_variant(truth, scenario, variant, 0.02, progress=False)
    assert item.result.meta["controller_settings"]["measurement"] == {"x_dot": "filtered", "time_constant": 0.002}
    assert "x_dot_filtered" in item.result.signals and item.result.meta["variant"] == "f"
