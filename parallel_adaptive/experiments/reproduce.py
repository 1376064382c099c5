"""The paper's comparison: scenarios × controller variants, their figures, metrics and details.

:func:`run` simulates one scenario of a robot's sidecar with one controller against
the robot's true parameters, the controller knowing only the scenario's nominal
set; :func:`run_variant` does so for a :class:`~parallel_adaptive.experiments.variants.Variant`
(gains, the parameters adapted, the measurement). :func:`reproduce` runs the
five-bar's set point and circle with the variants of
:func:`~parallel_adaptive.experiments.variants.paper_variants` (Section 4 of the
paper and its supplements) and writes the runs, the figures, the metrics tables
(:mod:`~parallel_adaptive.experiments.metrics_table`) and the numbers of
:mod:`~parallel_adaptive.experiments.details` into one folder, from which
:mod:`~parallel_adaptive.experiments.results_doc` writes docs/results.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..analysis.metrics import Metrics, compute_metrics
from ..controllers.registry import PAPER_GAINS, controller_kind
from ..exceptions import InvalidInputError
from ..files import Outputs, check_output_folder
from .metrics_table import (
    TABLE_COLUMNS,
    format_grouped_tables,
    format_metrics_table,
    format_metrics_text,
    metrics_rows,
    table_columns,
    write_metrics_table,
)
from .paper import PAPER_CONTROLLERS, PAPER_ROBOT, PAPER_SCENARIOS

if TYPE_CHECKING:
    from ..controllers.base import Controller
    from ..description.scenarios import Scenario
    from ..identification.parametrization import LinearParametrization
    from ..kinematics.robot import ParallelRobot
    from ..references import ReferenceSample
    from ..simulation.plant import Measurement
    from ..simulation.results import SimulationResult
    from .variants import Variant

__all__ = [
    "LONG_DURATION", "NOISE_SEED", "PAPER_CONTROLLERS", "PAPER_ROBOT", "PAPER_SCENARIOS", "PLANT_STEP", "Run",
    "TABLE_COLUMNS", "format_grouped_tables", "format_metrics_table", "format_metrics_text", "make_controller",
    "metrics_rows", "reproduce", "run", "run_variant", "table_columns", "write_metrics_table",
]

#: Plant step and control period [s]: RK4 at 1 ms, control sampled at 1 kHz with zero-order hold.
PLANT_STEP = 1e-3
#: Simulated time of the long runs (``reproduce(long=True)``) [s].
LONG_DURATION = 80.0
#: Seed of the measurement noise of the variants that have some.
NOISE_SEED = 1


@dataclass(frozen=True)
class Run:
    """One simulated scenario × controller.

    Attributes:
        scenario: Scenario name.
        controller: Controller name (one of :data:`~parallel_adaptive.controllers.registry.CONTROLLERS`).
        result: The recorded run.
        metrics: Its summary, with parameter errors for the adaptive controllers.
        wall_time: Wall-clock time of the simulation [s].
        variant: The variant run (:func:`run_variant`), or None.
        parametrization: The adaptive controller's parametrization, or None.
    """

    scenario: str
    controller: str
    result: SimulationResult
    metrics: Metrics
    wall_time: float
    variant: Variant | None = None
    parametrization: LinearParametrization | None = None


#: How many parametrizations a cache of :func:`make_controller` keeps (the oldest goes first).
PARAMETRIZATION_CACHE_SIZE = 4


def make_controller(kind: str, truth: ParallelRobot, scenario: Scenario, options: dict[str, Any] | None = None,
                    adapted: Iterable[str] | None = None,
                    parametrizations: dict | None = None) -> tuple[Controller, LinearParametrization | None]:
    """A controller of the given kind that knows only the scenario's nominal model.

    The backstepping law gets the scale-free default :class:`~parallel_adaptive.Gains`,
    unless the scenario sets ``gains`` (raw or scale-free, docs/gains.md) or
    ``options`` do: ``options`` are keyword arguments of the controller's class
    (e.g. ``{"projection": 0.5}``, the paper's raw ``{"k1": 2.0}``, the others then
    1) or fields of ``Gains`` (``{"bandwidth": 3.0}``, the others the defaults, or
    the scenario's). The other controllers keep their class's defaults.

    Args:
        kind: A controller name (:data:`~parallel_adaptive.controllers.registry.CONTROLLERS`).
        truth: The true robot; the scenario's nominal model is made from it.
        scenario: The scenario (its ``adaptation`` says what is uncertain).
        options: Keyword arguments of the controller's class.
        adapted: Lifted parameters the adaptive controllers adapt as θ1
            (``LinearParametrization(adapted=...)``); the base parameters if None.
        parametrizations: A cache of parametrizations by their model and settings,
            filled and reused (a campaign's runs share one nominal model); None to
            build one. A parametrization holds buffers: one cache per thread.

    Returns:
        ``(controller, parametrization)``; the parametrization is None for the
        model-based baselines (computed torque, PD + gravity on the nominal model).

    Raises:
        NameNotFoundError: No controller is called ``kind``.
    """
    from ..identification.parametrization import LinearParametrization

    controller = controller_kind(kind)
    nominal = scenario.nominal_robot(truth)
    gains = dict(options or {})
    if controller.scale_free:
        gains = _backstepping_gains(gains, scenario)
    if not controller.adaptive:
        return controller.cls(nominal, **gains), None
    adaptation = scenario.adaptation
    adapted = None if adapted is None else tuple(adapted)
    key = (str(nominal.description.path), tuple(sorted(nominal.parameters.items())),
           tuple(sorted(nominal.masses.items())), tuple(adaptation.uncertain), adaptation.inertia, adapted)
    parametrization = None if parametrizations is None else parametrizations.get(key)
    if parametrization is None:
        parametrization = LinearParametrization(nominal, adaptation.uncertain, inertia=adaptation.inertia,
                                                adapted=adapted)
        if parametrizations is not None:
            if len(parametrizations) >= PARAMETRIZATION_CACHE_SIZE:
                parametrizations.pop(next(iter(parametrizations)))
            parametrizations[key] = parametrization
    return controller.cls(parametrization, **gains), parametrization


def _backstepping_gains(options: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
    """The keyword arguments of the backstepping law: raw gains, or ``gains=Gains(...)``.

    Raw gains in ``options`` win; else the fields of Gains in ``options`` over the
    scenario's scale-free gains over the defaults; raw gains of the scenario are used
    when ``options`` set no gain.
    """
    from ..controllers.gains import Gains
    from ..controllers.registry import GAIN_FIELDS, RAW_GAINS

    raw = [key for key in RAW_GAINS if key in options]
    fields = {key: options.pop(key) for key in GAIN_FIELDS if key in options}
    if raw and (fields or "gains" in options):
        raise InvalidInputError(
            f"give either the paper's raw gains ({', '.join(RAW_GAINS)}) or scale-free gains "
            f"({', '.join(GAIN_FIELDS)}), not both: got {', '.join(raw + list(fields))}"
        )
    if raw or "gains" in options:
        return options
    if scenario.raw_gains and not fields:
        return {**options, **scenario.gains}
    base = {} if scenario.raw_gains else dict(scenario.gains or {})
    return {**options, "gains": Gains(**{**base, **fields})}


def run(truth: ParallelRobot, scenario: Scenario, kind: str, duration: float | None = None,
        progress: bool | None = None,
        on_sample: Callable[[Measurement, ReferenceSample | None], object] | None = None,
        options: dict[str, Any] | None = None) -> Run:
    """Simulate one scenario with one controller (plant = ``truth``) and summarise it.

    Args:
        truth: The plant, the robot with its true parameters.
        scenario: The scenario: reference, start, duration, what is uncertain.
        kind: The controller's name (:func:`make_controller`).
        duration: Simulated time [s]; the scenario's if None.
        progress: Progress bar of the simulation (see ``simulate``).
        on_sample: Called at every recorded sample (see ``simulate``).
        options: The controller's options (:func:`make_controller`).

    Returns:
        The run, with the scenario's name in ``result.meta["scenario"]`` and its
        metrics (parameter errors for the adaptive controllers).
    """
    from ..simulation import simulate

    controller, parametrization = make_controller(kind, truth, scenario, options)
    start = time.perf_counter()
    result = simulate(truth, controller, scenario.reference, duration or scenario.duration, PLANT_STEP,
                      q0=scenario.initial_configuration(truth), progress=progress, on_sample=on_sample)
    wall_time = time.perf_counter() - start
    result.meta["scenario"] = scenario.name
    metrics = compute_metrics(result, truth, parametrization)
    return Run(scenario.name, kind, result, metrics, wall_time)


def run_variant(truth: ParallelRobot, scenario: Scenario, variant: Variant, duration: float | None = None,
                progress: bool | None = None) -> Run:
    """Simulate one scenario with one controller variant (plant = ``truth``) and summarise it.

    The variant's options are the controller's (the backstepping law's raw gains
    included); a ``"filtered"`` measurement wraps it in
    :class:`~parallel_adaptive.controllers.measurement.FilteredTaskVelocity`, and noise
    on x is drawn with the seed :data:`NOISE_SEED`.

    Args:
        truth: The plant.
        scenario: The scenario.
        variant: The controller variant.
        duration: Simulated time [s]; the scenario's if None.
        progress: Progress bar of the simulation.

    Returns:
        The run, named by the variant's label, with ``result.meta["scenario"]`` and
        ``result.meta["variant"]`` set.
    """
    from ..controllers.measurement import FilteredTaskVelocity
    from ..simulation import simulate

    controller, parametrization = make_controller(variant.kind, truth, scenario, dict(variant.options),
                                                  adapted=variant.adapted)
    if variant.measurement == "filtered":
        controller = FilteredTaskVelocity(controller, variant.time_constant)
    noise = {"x": variant.x_noise} if variant.x_noise else None
    start = time.perf_counter()
    result = simulate(truth, controller, scenario.reference, duration or scenario.duration, PLANT_STEP,
                      q0=scenario.initial_configuration(truth), progress=progress, sensor_noise=noise,
                      seed=NOISE_SEED if noise else None)
    wall_time = time.perf_counter() - start
    result.meta["scenario"], result.meta["variant"] = scenario.name, variant.label
    metrics = compute_metrics(result, truth, parametrization)
    return Run(scenario.name, variant.label, result, metrics, wall_time, variant, parametrization)


def _variants(robot: str, controllers: Iterable[str] | None, measurement: str, time_constant: float,
              x_noise: float) -> tuple[Variant, ...]:
    """The variants of a reproduction: the paper's, or one per controller name.

    The backstepping law at the paper's gains, the others at their defaults.
    """
    from .variants import Variant, paper_variants

    if controllers is None and robot == PAPER_ROBOT:
        return paper_variants(measurement, time_constant, x_noise)
    kinds = PAPER_CONTROLLERS if controllers is None else tuple(controllers)
    for kind in kinds:
        controller_kind(kind)  # an unknown name fails before any run
    return tuple(Variant(kind, kind, tuple(PAPER_GAINS.items()) if controller_kind(kind).scale_free else (),
                         measurement=measurement, time_constant=time_constant, x_noise=x_noise)
                 for kind in kinds)


def reproduce(out_dir: str | Path, duration: float | None = None, scenarios: Iterable[str] = PAPER_SCENARIOS,
              controllers: Iterable[str] | None = None, robot: str = PAPER_ROBOT,
              progress: bool | None = None, log: Callable[[str], None] | None = None, *,
              variants: Iterable[Variant] | None = None, long: bool = False, measurement: str = "ideal",
              time_constant: float | None = None, x_noise: float = 0.0, save_runs: str = "comparison") -> list[Run]:
    """Run the paper's comparison and its supplements, and write everything into ``out_dir``.

    The variants are :func:`~parallel_adaptive.experiments.variants.paper_variants` on the
    five-bar (the backstepping law at the paper's raw gains ``k1 = k2 = β1 = β2 = 1``,
    :data:`~parallel_adaptive.controllers.registry.PAPER_GAINS`, whatever the scenario's
    ``gains``), or one per name of ``controllers``. Writes ``<scenario>_<label>.npz``
    for the runs of the ``save_runs`` group, the figure set of
    :func:`~parallel_adaptive.analysis.plotting.plot_paper_figures` per scenario (the
    two laws of the paper's comparison) and the figures of
    :mod:`~parallel_adaptive.analysis.study_plots`, ``metrics.csv``, ``metrics.md`` (a
    table per group) and ``metrics.json``, and ``details.json``
    (:func:`~parallel_adaptive.experiments.details.details`); with ``long``, also the
    80 s runs of both laws (``long_metrics.json``, ``long_*.png``). Each file is written
    atomically. ``out_dir`` is checked before the first run. If a write into it still
    fails later, that output and every later one are written to a new folder in the
    temporary directory instead (:class:`~parallel_adaptive.files.Outputs`), and the
    error raised at the end names both.

    Args:
        out_dir: Output folder (created).
        duration: Simulated time of every run [s]; each scenario's own if None.
        scenarios: The scenarios of the robot's sidecar to run.
        controllers: Controller names to run instead of the paper's variants.
        robot: Robot name or sidecar path; the plant is its ``actual`` set.
        progress: Progress bars of the simulations (see ``simulate``).
        log: Called with one line per finished run.
        variants: The variants to run, instead of the paper's or ``controllers``.
        long: Also run both laws for :data:`LONG_DURATION` on every scenario.
        measurement: ``"ideal"`` or ``"filtered"``: what the controllers of the comparison,
            K_v and tuned groups measure of ẋ (the measurement group keeps its own).
        time_constant: The filter's time constant [s] (default 5 ms).
        x_noise: Standard deviation of noise on their measured x [m].
        save_runs: The group whose runs are saved as ``.npz`` (``"all"``, or ``"none"``).

    Returns:
        Every run, the long ones last (their variants are labelled ``<label>-long``, group ``"long"``).

    Raises:
        OutputError: ``out_dir`` cannot be written (before any run), or a late write
            failed (after every run, with the fallback folder in the message).
        InvalidInputError: An unknown measurement or ``save_runs``, a negative noise or
            time constant, or an unknown controller name.
    """
    from ..analysis.plotting import plot_paper_figures
    from ..analysis.study_plots import plot_study_figures
    from ..controllers.measurement import DEFAULT_TIME_CONSTANT
    from ..description.scenarios import load_scenario
    from ..kinematics.robot import load_robot
    from .details import details, long_details
    from .variants import GROUPS

    if save_runs not in ("all", "none", *GROUPS):
        raise InvalidInputError(f"save_runs must be one of: all, none, {', '.join(GROUPS)}; got {save_runs!r}")
    started = time.perf_counter()
    outputs = Outputs(check_output_folder(out_dir, "output folder"))
    time_constant = DEFAULT_TIME_CONSTANT if time_constant is None else time_constant
    chosen = tuple(variants) if variants is not None else _variants(robot, controllers, measurement, time_constant,
                                                                     x_noise)
    truth = load_robot(robot, parameters="actual")
    runs, long_runs = [], []
    for scenario_name in scenarios:
        scenario = load_scenario(truth, scenario_name)
        overlay = {}
        for variant in chosen:
            item = run_variant(truth, scenario, variant, duration, progress)
            if save_runs == "all" or variant.group == save_runs:
                outputs.write(lambda folder, item=item, name=f"{scenario_name}_{variant.label}.npz":
                              item.result.save(folder / name))
            if variant.group == "comparison" and variant.kind in PAPER_CONTROLLERS and variant.adapted is None:
                overlay[variant.kind] = item.result
            runs.append(item)
            if log is not None:
                log(f"{scenario_name:<10} {variant.label:<36} {item.result.t[-1]:.1f} s simulated in "
                    f"{item.wall_time:.1f} s, {item.result.status}")
        if overlay:
            outputs.write(lambda folder, overlay=overlay, name=scenario_name: plot_paper_figures(overlay, name, folder))
        if long:
            for variant in chosen:
                if variant.group == "comparison" and variant.adapted is None:
                    variant = replace(variant, label=f"{variant.label}-long", group="long")
                    item = run_variant(truth, scenario, variant, LONG_DURATION, progress)
                    long_runs.append(item)
                    if log is not None:
                        log(f"{scenario_name:<10} {variant.label:<36} {item.result.t[-1]:.1f} s "
                            f"simulated in {item.wall_time:.1f} s, {item.result.status}")
    entries = [(r.scenario, r.controller, r.metrics) for r in runs]
    groups = {r.controller: r.variant.group if r.variant else "comparison" for r in runs}
    annotations = {r.controller: _annotation(r) for r in runs}
    outputs.write(lambda folder: write_metrics_table(entries, folder, groups=groups, annotations=annotations))
    outputs.write(lambda folder: plot_study_figures(runs, truth, folder, long_runs=long_runs))
    if long_runs:
        outputs.write(lambda folder: _write_json(folder / "long_metrics.json", long_details(long_runs, truth)))
    numbers = details(runs, truth)
    numbers["wall_time"] = {"total": time.perf_counter() - started, "runs": sum(r.wall_time for r in runs),
                            "long_runs": sum(r.wall_time for r in long_runs), "count": len(runs),
                            "long_count": len(long_runs)}
    outputs.write(lambda folder: _write_json(folder / "details.json", numbers))
    outputs.finish()
    return runs + long_runs


def _annotation(item: Run) -> dict[str, Any]:
    """What ``metrics.json`` says of a run besides its metrics: its variant."""
    variant = item.variant
    if variant is None:
        return {}
    return {"kind": variant.kind, "group": variant.group, "options": dict(variant.options),
            "adapted": list(variant.adapted) if variant.adapted else None, "measurement": variant.measurement,
            "time_constant": variant.time_constant if variant.measurement == "filtered" else None,
            "x_noise": variant.x_noise, "wall_time": item.wall_time}


def _write_json(path: Path, values: Any) -> Path:
    import json

    from ..files import write_text

    return write_text(path, json.dumps(values, indent=1, default=float) + "\n")
