"""docs/results.md, written from a reproduction: a template filled with the numbers of its runs.

``python -m parallel_adaptive reproduce --long --out results --doc docs/results.md``
runs the comparison, copies its data (``metrics.json``, ``details.json``,
``long_metrics.json``) into ``docs/results/`` and the figures the page shows into
``docs/images/results/``, and writes the page from ``results_template.md`` and that
data, together with the gain search's and the claims study's files of
``docs/results/`` (``tuning.json``, ``claims.json``, from ``benchmarks/``). The
committed page is that output, and ``tests/test_results_doc.py`` renders it again
from the committed data: a number that changes without the page fails the tests.

The template is Markdown with three forms of placeholder:

* ``{{path|format}}``: a value of the context (:func:`context`), its path split on
  ``/`` (``m/setpoint/backstepping/torque_variation_all``), formatted with a Python
  format spec, or ``pct`` (signed percent), ``mm:SPEC`` (× 1e3) or ``deg:SPEC``;
* ``{{#path}} ... {{/path}}``: the text between, when the value is there and true;
* ``{{^path}} ... {{/path}}``: the text between, when it is not.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..exceptions import InvalidInputError
from ..files import atomic_file, check_output_file, check_output_folder, write_text
from .claims import CLAIMS, metric_value, relative_difference, verdict

#: The reproduction's data files copied next to the page, and the benchmarks' files read there.
RUN_FILES = ("metrics.json", "details.json", "long_metrics.json")
STUDY_FILES = ("tuning.json", "claims.json")
TEMPLATE = Path(__file__).with_name("results_template.md")
#: The pairs of runs compared claim by claim: (key, column title or None to leave it out of the table,
#: backstepping label, contrast label).
PAIRS = (
    ("paper", "paper gains", "backstepping", "adaptive-jacobian"),
    ("theta1", "paper's θ1, paper gains", "backstepping-paper-theta1", "adaptive-jacobian"),
    ("tuned", "tuned gains", "backstepping-tuned", "adaptive-jacobian-tuned"),
    ("filtered", "ẋ filtered, x noisy", "backstepping-filtered-noisy-x", "adaptive-jacobian-filtered-noisy-x"),
    ("noisy", None, "backstepping-noisy-x", "adaptive-jacobian-noisy-x"),
    ("filter", None, "backstepping-filtered", "adaptive-jacobian-filtered"),
)
_PLACEHOLDER = re.compile(r"\{\{([^#^/{}|][^{}|]*)(?:\|([^{}]*))?\}\}")
_BLOCK = re.compile(r"\{\{([#^])([^{}]+)\}\}(.*?)\{\{/\2\}\}", re.S)
_IMAGE = re.compile(r"\(images/results/([\w.\-]+\.png)\)")


def data_folder(doc: str | Path) -> Path:
    """The folder of a page's data: ``docs/results/`` for ``docs/results.md``."""
    doc = Path(doc)
    return doc.parent / doc.stem


def image_folder(doc: str | Path) -> Path:
    """The folder of a page's figures: ``docs/images/results/`` for ``docs/results.md``."""
    doc = Path(doc)
    return doc.parent / "images" / doc.stem


def load_data(folder: str | Path) -> dict[str, Any]:
    """The JSON files of a data folder, by stem (``metrics``, ``details``, ...); missing ones are left out."""
    folder = Path(folder)
    data = {}
    for name in RUN_FILES + STUDY_FILES:
        path = folder / name
        if path.is_file():
            data[path.stem] = json.loads(path.read_text())
    if "metrics" not in data:
        raise InvalidInputError(f"{folder} holds no metrics.json; run reproduce with --doc, or give its --out folder")
    return data


# -- the context ----------------------------------------------------------------------------------
def _by_run(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{scenario: {controller: row}}``, each row with ``rate_variation_all`` added."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for row in rows:
        row = dict(row)
        if row.get("rate_variation") is not None:
            row["rate_variation_all"] = metric_value(row, "rate_variation_all")
        out.setdefault(row["scenario"], {})[row["controller"]] = row
    return out


def _tables(rows: list[dict[str, Any]]) -> dict[str, str]:
    """The Markdown table of each group, as ``reproduce --markdown`` prints it."""
    from ..analysis.metrics import Metrics
    from .metrics_table import format_metrics_table, metrics_rows

    groups: dict[str, list] = {}
    for row in rows:
        groups.setdefault(row.get("group", "comparison"), []).append(
            (row["scenario"], row["controller"], Metrics.from_dict(row)))
    return {group: format_metrics_table(metrics_rows(entries)).rstrip("\n") for group, entries in groups.items()}


def _claims_table(runs: Mapping[str, Mapping[str, Any]], study: Mapping[str, Any] | None) -> str:
    """One line per claim: the relative difference and verdict of each pair of runs, and of the study."""
    pairs = [p for p in PAIRS if p[1] is not None
             and all(label in runs.get(s, {}) for s in ("setpoint", "circle") for label in p[2:])]
    sets = list(study["claims"]) if study else []
    headers = ["claim", "paper's figures", "metric"] + [title for _, title, *_ in pairs] + [
        f"study: {name} (n, p)" for name in sets]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * 3 + "---|" * (len(headers) - 3)]
    for claim in CLAIMS:
        cells = [f"{claim.scenario}: {claim.text}", claim.figures, f"`{claim.metric}` ({claim.direction})"]
        for _, _, a, b in pairs:
            x = metric_value(runs[claim.scenario][a], claim.metric)
            y = metric_value(runs[claim.scenario][b], claim.metric)
            cells.append(f"{_percent(relative_difference(x, y))}: {verdict(claim, x, y)}")
        for name in sets:
            result = study["claims"][name][claim.key]
            cells.append(f"{_percent(result['median'])} ({result['n']}, {result['p_value']:.2g}): {result['verdict']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _study_table(study: Mapping[str, Any]) -> str:
    """Per gain set and claim: the median of ``backstepping / contrast − 1`` and its 95 % interval, wins, p, verdict."""
    lines = ["| gains | claim | median | its 95 % interval | paper's way | Wilcoxon p | verdict |",
             "|---|---|---:|---:|---:|---:|---|"]
    for name, claims in study["claims"].items():
        for claim in CLAIMS:
            r = claims[claim.key]
            lines.append(f"| {name} | {claim.scenario}: {claim.text} | {_percent(r['median'])} | "
                         f"{_interval(r['low'], r['high'])} | {r['wins']}/{r['n']} | "
                         f"{r['p_value']:.2g} | {r['verdict']} |")
    return "\n".join(lines)


def _completion_table(study: Mapping[str, Any]) -> str:
    """Per gain set and scenario: how many runs of each law completed, and when the others stopped."""
    lines = ["| gains | scenario | backstepping completed | contrast completed | the others stopped |",
             "|---|---|---:|---:|---|"]
    rows = study["rows"]
    for gains in study["settings"]["gain_sets"]:
        for scenario in study["settings"]["scenarios"]:
            cells, stopped = [], []
            for law in ("backstepping", "contrast"):
                mine = [r for r in rows if r["scenario"] == scenario and r["controller"] == gains[law]
                        and r.get("noise") == gains.get("noise")]
                cells.append(f"{sum(r['status'] == 'completed' for r in mine)}/{len(mine)}")
                for status in sorted({r["status"] for r in mine} - {"completed"}):
                    times = [float(m.group(1)) for r in mine if r["status"] == status
                             for m in [re.match(r"t = ([0-9.]+) s", r["reason"])] if m]
                    count = sum(r["status"] == status for r in mine)
                    span = f" at t = {min(times):.2f}–{max(times):.2f} s" if times else ""
                    stopped.append(f"{law}: {count} × {status.replace('_', ' ')}{span}")
            lines.append(f"| {gains['name']} | {scenario} | {cells[0]} | {cells[1]} | {'; '.join(stopped) or '–'} |")
    return "\n".join(lines)


def _interval(low: float, high: float) -> str:
    return "–" if not (math.isfinite(low) and math.isfinite(high)) else f"{_percent(low)} to {_percent(high)}"


def _percent(value: float) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{100 * value:+.1f} %"


def context(data: Mapping[str, Any]) -> dict[str, Any]:
    """The values a template reads, by name.

    ``m`` (metrics by scenario and run), ``d`` (details), ``long``, ``tuning``,
    ``claims`` (the files), ``table`` (a Markdown table per group), ``claims_table``,
    ``study_table``, ``r/<claim>/<pair>`` (relative differences) and
    ``v/<claim>/<pair>`` (verdicts) of :data:`PAIRS` (``paper``, ``tuned``, ``filtered``).
    """
    runs = _by_run(data["metrics"])
    values: dict[str, Any] = {"m": runs, "d": data.get("details", {}), "table": _tables(data["metrics"]),
                              "tuning": data.get("tuning"), "claims": data.get("claims")}
    if "long_metrics" in data:
        values["long"] = _by_run(data["long_metrics"])
    values["claims_table"] = _claims_table(runs, data.get("claims"))
    if data.get("claims"):
        values["study_table"] = _study_table(data["claims"])
        values["completion_table"] = _completion_table(data["claims"])
    values["r"], values["v"] = {}, {}
    for claim in CLAIMS:
        for key, _, a, b in PAIRS:
            mine = runs.get(claim.scenario, {})
            if a in mine and b in mine:
                x, y = metric_value(mine[a], claim.metric), metric_value(mine[b], claim.metric)
                values["r"].setdefault(claim.key, {})[key] = relative_difference(x, y)
                values["v"].setdefault(claim.key, {})[key] = verdict(claim, x, y)
    values["holds"] = {claim: {key: text == "holds" for key, text in pairs.items()}
                       for claim, pairs in values["v"].items()}
    values["kv"] = _kv_summary(runs)
    setpoint = runs.get("setpoint", {})
    if all(label in setpoint for label in ("backstepping", "backstepping-paper-theta1", "adaptive-jacobian")):
        tv = {label: setpoint[label]["torque_variation_all"] for label in
              ("backstepping", "backstepping-paper-theta1", "adaptive-jacobian")}
        values["theta1_effect"] = {
            "relative": relative_difference(tv["backstepping-paper-theta1"], tv["backstepping"]),
            "larger": abs(tv["backstepping-paper-theta1"] / tv["backstepping"] - 1)
            > abs(tv["backstepping"] / tv["adaptive-jacobian"] - 1)}
    return values


def _kv_summary(runs: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Of the contrast's K_v values on the set point: how many leave backstepping faster and smoother by 5 %."""
    setpoint = runs.get("setpoint", {})
    reference = setpoint.get("backstepping")
    labels = [label for label in setpoint if label.startswith("adaptive-jacobian-kv")] + (
        ["adaptive-jacobian"] if "adaptive-jacobian" in setpoint else [])
    if reference is None or not labels:
        return {}
    better = 0
    for label in labels:
        row = setpoint[label]
        faster = relative_difference(reference["integral_error"], row["integral_error"]) <= -0.05
        smoother = relative_difference(reference["torque_variation_all"], row["torque_variation_all"]) <= -0.05
        better += bool(faster and smoother)
    return {"count": len(labels), "both_better": better, "none_better": better == 0}


# -- rendering -------------------------------------------------------------------------------------
def lookup(values: Mapping[str, Any], path: str) -> Any:
    """The value at a ``/``-separated path (list indices as numbers).

    Raises:
        KeyError: No value there.
    """
    value: Any = values
    for part in path.strip().split("/"):
        if isinstance(value, list):
            value = value[int(part)]
        elif isinstance(value, Mapping) and part in value:
            value = value[part]
        else:
            raise KeyError(path)
    return value


def _format(value: Any, spec: str | None) -> str:
    if spec is None or spec == "":
        return str(value)
    if isinstance(value, float) and math.isinf(value):
        return "never"
    if spec == "pct":
        return _percent(value)
    if spec.startswith("%"):
        return format(100 * value, spec[1:]) + " %"
    if spec == "len":
        return str(len(value))
    if spec.startswith("mm:"):
        return format(1e3 * value, spec[3:])
    if spec.startswith("deg:"):
        return format(math.degrees(value), spec[4:])
    return format(value, spec)


def render(template: str, values: Mapping[str, Any]) -> str:
    """Fill a template (see the module); runs of blank lines that blocks leave are made one.

    Raises:
        InvalidInputError: A placeholder names no value of the context.
    """
    def block(match: re.Match) -> str:
        try:
            present = bool(lookup(values, match.group(2)))
        except (KeyError, IndexError, ValueError):
            present = False
        return match.group(3) if present == (match.group(1) == "#") else ""

    previous = None
    while previous != template:  # blocks may nest
        previous, template = template, _BLOCK.sub(block, template)

    def fill(match: re.Match) -> str:
        try:
            return _format(lookup(values, match.group(1)), match.group(2))
        except (KeyError, IndexError, ValueError) as error:
            raise InvalidInputError(f"the results template names {match.group(0)}, which the data do not hold "
                                    f"({type(error).__name__}: {error})") from None

    return re.sub(r"\n{3,}", "\n\n", _PLACEHOLDER.sub(fill, template))


def render_results_doc(folder: str | Path, template: str | Path = TEMPLATE) -> str:
    """The page from a data folder (``docs/results/``) and the template."""
    return render(Path(template).read_text(), context(load_data(folder)))


def figures_of(text: str) -> list[str]:
    """The figures a page shows (``images/results/NAME.png``), in order."""
    return list(dict.fromkeys(_IMAGE.findall(text)))


def check_doc_target(doc: str | Path) -> Path:
    """Check, before any run, that the page, its data folder and its figure folder can be written.

    Raises:
        OutputError: One of them cannot.
    """
    doc = check_output_file(doc, "--doc")
    check_output_folder(data_folder(doc), "--doc data folder")
    check_output_folder(image_folder(doc), "--doc figure folder")
    return doc


def write_results_doc(out_dir: str | Path, doc: str | Path, template: str | Path = TEMPLATE) -> list[Path]:
    """Write the page from the outputs of ``reproduce`` in ``out_dir`` (see the module).

    The run's data files replace those of the data folder (a ``long_metrics.json``
    there is removed when the run has none); the benchmarks' files stay.

    Returns:
        The page, its data folder and its figure folder.

    Raises:
        InvalidInputError: ``out_dir`` holds no ``metrics.json``, or a figure the page shows.
        OutputError: A file cannot be written.
    """
    out_dir, doc = Path(out_dir), check_doc_target(doc)
    folder, images = check_output_folder(data_folder(doc)), check_output_folder(image_folder(doc))
    if not (out_dir / "metrics.json").is_file():
        raise InvalidInputError(f"{out_dir} holds no metrics.json: give the --out folder of a reproduce run")
    folder.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        if (out_dir / name).is_file():
            write_text(folder / name, (out_dir / name).read_text())
        elif (folder / name).is_file():
            (folder / name).unlink()
    text = render_results_doc(folder, template)
    images.mkdir(parents=True, exist_ok=True)
    for name in figures_of(text):
        source = out_dir / name
        if not source.is_file():
            raise InvalidInputError(f"the page shows images/results/{name}, which {out_dir} does not hold")
        with atomic_file(images / name) as stream:
            stream.write(source.read_bytes())
    write_text(doc, text)
    return [doc, folder, images]
