"""docs/results.md is its data rendered, and the data are what the code gives now.

* The committed page equals the template filled with the committed data
  (docs/results/*.json): a number edited by hand, or data regenerated without the
  page, fails here.
* The comparison table of the page holds each run's metrics of metrics.json, read
  back cell by cell and compared with the raw values (an oracle apart from the
  table's formatter).
* Two of the page's runs are simulated again (20 s each) and their metrics and
  details compared with the committed data: code that changes a number fails here
  until ``reproduce --long --doc docs/results.md`` is run again.
* The tuned gains the package runs are the gain search's, and the claims study ran them.
* The renderer: values, formats, blocks, and clear errors.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.description.scenarios import load_scenario
from parallel_adaptive.exceptions import InvalidInputError
from parallel_adaptive.experiments import results_doc
from parallel_adaptive.experiments.details import details
from parallel_adaptive.experiments.paper import TUNED_GAINS
from parallel_adaptive.experiments.reproduce import run_variant
from parallel_adaptive.experiments.variants import paper_variants

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGE = DOCS / "results.md"
DATA = DOCS / "results"


@pytest.fixture(scope="module")
def metrics_rows():
    return json.loads((DATA / "metrics.json").read_text())


def test_the_committed_page_is_its_data_rendered():
    assert results_doc.render_results_doc(DATA) == PAGE.read_text()


def test_the_page_shows_only_figures_it_has():
    for name in results_doc.figures_of(PAGE.read_text()):
        assert (DOCS / "images" / "results" / name).is_file(), name


def _table(text: str, first_row: str) -> list[list[str]]:
    """The rows of the Markdown table whose first body row starts with ``first_row``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(first_row))
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def test_the_comparison_table_holds_the_runs_metrics(metrics_rows):
    rows = _table(PAGE.read_text(), "| setpoint | backstepping |")
    by_run = {(row["scenario"], row["controller"]): row for row in metrics_rows}
    checked = 0
    for cells in rows:
        row = by_run[(cells[0], cells[1])]
        assert row["group"] == "comparison"
        # columns: rms, rms last 20 %, max, settling, ∫|e|, rms τ, peak τ, τ TV, θ̃7, θ̃1
        expected = [(2, 1e3 * row["rms_error"], 3), (4, 1e3 * row["max_error"], 2), (6, 1e3 * row["integral_error"], 2),
                    (7, row["rms_torque_all"], 4), (8, row["peak_torque_all"], 4), (9, row["torque_variation_all"], 3),
                    (10, 1e3 * row["theta7_error_norm"], 2), (11, row["theta1_relative_error"], 3)]
        for column, value, digits in expected:
            assert float(cells[column]) == pytest.approx(value, abs=0.51 * 10.0**-digits), (cells[:2], column)
        settling = row["settling_time"]
        assert cells[5] == ("never" if math.isinf(settling) else f"{settling:.2f}")
        checked += 1
    assert checked == 6  # 2 scenarios × (backstepping, its paper-θ1 variant, the contrast)


@pytest.mark.parametrize(("scenario", "label"), [("setpoint", "backstepping"), ("circle", "adaptive-jacobian")])
def test_the_committed_data_are_what_the_code_gives(scenario, label, metrics_rows):
    """Rerun one run of the page and compare every number of its metrics and details (1e-6 relative)."""
    truth = pa.load_robot("five_bar", "actual")
    variant = next(v for v in paper_variants() if v.label == label)
    item = run_variant(truth, load_scenario(truth, scenario), variant, progress=False)
    committed = next(r for r in metrics_rows if r["scenario"] == scenario and r["controller"] == label)
    fresh = item.metrics.as_dict()
    for key, value in fresh.items():
        if isinstance(value, float | list) and key in committed:
            np.testing.assert_allclose(np.asarray(value, dtype=float), np.asarray(committed[key], dtype=float),
                                       rtol=1e-6, atol=1e-12, err_msg=key)
    numbers = details([item], truth)["scenarios"][scenario]["runs"][label]
    stored = json.loads((DATA / "details.json").read_text())["scenarios"][scenario]["runs"][label]
    for key in ("peak_error_time", "decay_rate", "theta7_final", "sigma_min", "theta7_share_in_passages"):
        np.testing.assert_allclose(np.asarray(_flat(numbers[key])), np.asarray(_flat(stored[key])), rtol=1e-6,
                                   atol=1e-12, err_msg=key)


def _flat(value):
    if isinstance(value, dict):
        return [v for k in sorted(value) for v in _flat(value[k])]
    return list(np.ravel(value))


def test_the_tuned_gains_are_the_searchs_and_the_studys():
    tuning = json.loads((DATA / "tuning.json").read_text())
    assert TUNED_GAINS == {kind: search["best"] for kind, search in tuning["searches"].items()}
    for kind, search in tuning["searches"].items():
        # the best point is the cheapest evaluated, and each move lowered J by at least the tolerance
        assert search["cost"] == min(point["cost"] for point in search["evaluations"])
        costs = [search["start_cost"]] + [move[2] for move in search["moves"]]
        assert all(b < a * (1 - tuning["tolerance"]) for a, b in zip(costs, costs[1:], strict=False)), kind
    claims = json.loads((DATA / "claims.json").read_text())
    assert claims["settings"]["tuned_gains"] == TUNED_GAINS


# -- the renderer --------------------------------------------------------------------------------
def test_values_formats_and_blocks():
    values = {"a": {"b": 0.0123, "list": [1.5, 2.5], "yes": True, "no": False, "inf": math.inf}, "s": "text"}
    template = ("{{a/b|.3f}} {{a/b|mm:.1f}} {{a/b|pct}} {{a/b|%.0f}} {{a/list/1}} {{a/list|len}} {{s}} {{a/inf|.2f}}"
                "{{#a/yes}} shown{{#a/no}} hidden{{/a/no}}{{/a/yes}}{{^a/no}} inverse{{/a/no}}"
                "{{#a/missing}} x{{/a/missing}}")
    assert results_doc.render(template, values) == "0.012 12.3 +1.2 % 1 % 2.5 2 text never shown inverse"


def test_a_placeholder_without_data_is_an_error():
    with pytest.raises(InvalidInputError, match=re.escape("the results template names {{a/c|.2f}}, which the data do "
                                                          "not hold")):
        results_doc.render("x {{a/c|.2f}}", {"a": {"b": 1.0}})


def test_writing_the_page_replaces_the_runs_data_and_copies_its_figures(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    for name in ("metrics.json", "details.json"):
        (out / name).write_text((DATA / name).read_text())
    doc = tmp_path / "docs" / "results.md"
    folder = results_doc.data_folder(doc)
    folder.mkdir(parents=True)
    for name in ("tuning.json", "claims.json"):
        (folder / name).write_text((DATA / name).read_text())
    (folder / "long_metrics.json").write_text("[]")  # from an older run: must go
    figures = [name for name in results_doc.figures_of(PAGE.read_text()) if "long" not in name]
    for name in figures[1:]:
        (out / name).write_bytes(b"\x89PNG")
    with pytest.raises(InvalidInputError, match=re.escape(f"the page shows images/results/{figures[0]}, which {out} "
                                                          "does not hold")):
        results_doc.write_results_doc(out, doc)
    (out / figures[0]).write_bytes(b"\x89PNG")
    written = results_doc.write_results_doc(out, doc)
    assert written == [doc, folder, tmp_path / "docs" / "images" / "results"]
    assert not (folder / "long_metrics.json").exists()
    text = doc.read_text()
    assert "`reproduce --long` adds them" in text and "circle_long_error.png" not in text
    assert sorted(p.name for p in written[2].iterdir()) == sorted(figures)


def test_a_folder_without_metrics_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="holds no metrics.json: give the --out folder of a reproduce run"):
        results_doc.write_results_doc(tmp_path, tmp_path / "docs" / "results.md")
