"""The speed of the per-step path in one run: a table, ratios, a profile and the targets.

For every robot of robots/ with scenarios, this script times (µs per call):

* kinematics: forward kinematics from a warm start, ``P``, ``Ṗ w`` and ``J_T`` (the
  path and calls of ``benchmarks/kinematics.py``);
* dynamics: ``dynamics.forward_dynamics``, and one RK4 plant step at dt = 1 ms with
  the default plant (``ClosedLoopPlant.step_projected``), the reduced one
  (``ClosedLoopPlant.step``) and a plant on ``pin.constraintDynamics`` with
  Baumgarte stabilisation and no projection (:class:`BaumgartePlant`, written here
  for the comparison);
* regressors: ``Y1`` of the robot's own model, the lifted base-parameter ``Y1`` (from
  a precomputed evaluation, as a controller calls it, and as a public call that
  evaluates the state itself) and ``Y7``;
* one step of each controller, from a measurement of ``plant.measure`` and the
  scenario's reference sample;

then each optimised path against the straightforward one it replaces (ratios and
the largest difference of their outputs), the share of each step spent inside
Pinocchio calls (``benchmarks/profiling.py``), the closure drift of the default
plant and of the Baumgarte plant over a 10 s zero-torque motion of the five-bar,
the real-time factor of a 10 s closed-loop run (five-bar, backstepping, 1 kHz
control, RK4 plant at 1 ms), a cProfile of the five-bar's controller and plant
steps, and where each target of the per-step path stands.

Every time is measured twice per run of calls: CPU time of the process
(``time.process_time``) and wall time (``time.perf_counter``). On a shared machine
the wall time includes the waits for a core; the CPU time does not, and is the
figure the targets are judged on. Each measurement is ``--repeat`` runs of as many
calls as fill ``--run-time`` seconds, after a warm-up; the tables give the median
over the runs (min–max in the first table and the JSON). The load average is
printed at the start and end.

Usage::

    python benchmarks/run.py                   # 9 runs of 40 ms each: about 80 s on a shared 2-core machine
    python benchmarks/run.py --quick           # 3 runs of 10 ms each: about 20 s
    python benchmarks/run.py --robots five_bar --json benchmarks/results/five_bar.json
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))

import checkout  # noqa: F401,E402  (this checkout's parallel_adaptive)
from kinematics import PATH_POINTS, active_path, discover_robots  # noqa: E402
from kinematics import environment as kinematics_environment  # noqa: E402
from oracles import kinematics as kinematics_oracle  # noqa: E402
from oracles import lifting as lifting_oracle  # noqa: E402
from oracles import plant as plant_oracle  # noqa: E402
from oracles import regressors as regressor_oracle  # noqa: E402
from profiling import pinocchio_share, profile_five_bar  # noqa: E402
from tables import ROWS, format_load, format_tables  # noqa: E402

import parallel_adaptive as pa  # noqa: E402
from parallel_adaptive.description.scenarios import load_scenario, scenario_names  # noqa: E402
from parallel_adaptive.dynamics import reduced as dyn  # noqa: E402
from parallel_adaptive.dynamics import regressors as rg  # noqa: E402
from parallel_adaptive.kinematics import state as ks  # noqa: E402
from parallel_adaptive.simulation import ClosedLoopPlant, TreeDynamics  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_JSON = ROOT / "benchmarks" / "results" / "run.json"
DT = 1e-3  # [s] plant step
BAUMGARTE_KP = 100.0  # [1/s²]
BAUMGARTE_KD = 20.0  # [1/s], critically damped: Kd = 2 √Kp


# -- timing ----------------------------------------------------------------------------
@dataclass(frozen=True)


class Timing:
    """Time per call [µs] over the repeated runs: CPU time and wall time."""

    cpu_median: float
    cpu_min: float
    cpu_max: float
    wall_median: float
    wall_min: float
    wall_max: float
    number: int
    cpu_runs: list[float]
    wall_runs: list[float]


@dataclass(frozen=True)


class Budget:
    """How long to measure: ``repeat`` runs of about ``run_time`` seconds each."""

    repeat: int
    run_time: float


def _calibrate(call, budget: Budget) -> int:
    """A warm-up call, then the number of calls that fill ``budget.run_time``."""
    call()
    start, n = time.perf_counter(), 0
    while True:
        call()
        n += 1
        elapsed = time.perf_counter() - start
        if elapsed >= 0.2 * budget.run_time or n >= 1000:
            return max(1, math.ceil(budget.run_time / (elapsed / n)))


def _timed_run(call, number: int) -> tuple[float, float]:
    """CPU and wall time per call of ``number`` calls [µs]."""
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(number):
        call()
    w1, c1 = time.perf_counter(), time.process_time()
    return (c1 - c0) / number * 1e6, (w1 - w0) / number * 1e6


def _timing(runs: list[tuple[float, float]], number: int) -> Timing:
    cpu, wall = [r[0] for r in runs], [r[1] for r in runs]
    return Timing(statistics.median(cpu), min(cpu), max(cpu), statistics.median(wall), min(wall), max(wall),
                  number, cpu, wall)


def measure(*calls, budget: Budget) -> list[Timing]:
    """Time each of ``calls``: a warm-up, a calibration, then ``budget.repeat`` timed runs.

    With several calls, their runs alternate (run 1 of each, run 2 of each, ...), so
    that all of them see the same load of a shared machine.
    """
    numbers = [_calibrate(call, budget) for call in calls]
    runs = [[] for _ in calls]
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(budget.repeat):
            for call, number, out in zip(calls, numbers, runs, strict=True):
                out.append(_timed_run(call, number))
    finally:
        if enabled:
            gc.enable()
    return [_timing(out, number) for out, number in zip(runs, numbers, strict=True)]


def _ratio(slow: Timing, fast: Timing, key: str) -> float:
    """Median over the alternating runs of slow / fast."""
    return statistics.median(s / f for s, f in zip(getattr(slow, f"{key}_runs"), getattr(fast, f"{key}_runs"),
                                                   strict=True))


def _largest(*pairs) -> float:
    """Largest absolute difference over pairs of arrays."""
    return max(float(np.max(np.abs(np.asarray(a) - np.asarray(b)), initial=0.0)) for a, b in pairs)


def _relative(a, b) -> float:
    return _largest((a, b)) / max(1.0, float(np.max(np.abs(b), initial=0.0)))


# -- the comparison plant ------------------------------------------------------------
class BaumgartePlant:
    """RK4 on the tree's (q, v) with ``pin.constraintDynamics`` and Baumgarte stabilisation.

    The closures are Pinocchio rigid constraints (built as the default plant builds
    them); their drift is fought by the constraint acceleration
    ``−Kp e − Kd ė`` (``RigidConstraintModel.setBaumgarteCorrectorParameters``), and
    nothing is projected back on the mechanism: the state keeps whatever closure
    error the integration leaves.

    Args:
        robot: The mechanism.
        kp, kd: Baumgarte gains [1/s², 1/s]; 0, 0 for the uncorrected dynamics.
    """

    def __init__(self, robot, kp: float = BAUMGARTE_KP, kd: float = BAUMGARTE_KD):
        self.model = robot.model
        self.idx_v_actuated = robot.idx_v_actuated
        self.acceleration = TreeDynamics(robot, baumgarte=(kp, kd)).acceleration

    def step(self, q, v, tau_active, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of the full state; returns the new (q, v) of the tree."""
        model = self.model
        tau = np.zeros(model.nv)
        tau[self.idx_v_actuated] = tau_active
        h = 0.5 * dt
        a1 = self.acceleration(q, v, tau)
        v2 = v + h * a1
        a2 = self.acceleration(pin.integrate(model, q, h * v), v2, tau)
        v3 = v + h * a2
        a3 = self.acceleration(pin.integrate(model, q, h * v2), v3, tau)
        v4 = v + dt * a3
        a4 = self.acceleration(pin.integrate(model, q, dt * v3), v4, tau)
        q_new = pin.integrate(model, q, (dt / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
        return q_new, v + (dt / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


class StraightforwardParametrization(pa.LinearParametrization):
    """A parametrization whose per-step calls take the straightforward paths.

    ``evaluate`` is the tests' oracle (each sample model's own ``P``, ``Ṗ``, ``J_T``
    by separate Jacobian calls and SVD) and ``dynamic_regressor`` is the lifted
    regressor of every sample (``lifted_dynamic_regressor``) restricted to the base
    columns. A controller built on it computes the same step as one built on the
    parametrization itself, the slow way.
    """

    def __init__(self, parametrization):  # the parametrization's state, shared; no construction again
        self.__dict__.update(parametrization.__dict__)
        self._parametrization = parametrization

    def evaluate(self, q, v, check: bool = True):
        return lifting_oracle.evaluate(self._parametrization, q, v)

    def dynamic_regressor(self, q, v, w, w_dot, evaluation=None, check: bool = True):
        par = self._parametrization
        evaluation = evaluation or lifting_oracle.evaluate(par, q, v)
        return par.lifted_dynamic_regressor(q, v, w, w_dot, evaluation=evaluation)[:, par.base_columns]


# -- one robot -------------------------------------------------------------------------
def _comparison(label, fast_name, fast, slow_name, slow, agreement, budget) -> dict:
    """The two paths timed in alternating runs; the ratio is the median of slow / fast over the run pairs."""
    fast_timing, slow_timing = measure(fast, slow, budget=budget)
    return {
        "label": label,
        "fast": fast_name,
        "straightforward": slow_name,
        "fast_timing": asdict(fast_timing),
        "straightforward_timing": asdict(slow_timing),
        "ratio_cpu": _ratio(slow_timing, fast_timing, "cpu"),
        "ratio_wall": _ratio(slow_timing, fast_timing, "wall"),
        "largest_difference": agreement,
    }


def scenario_parametrization(robot, scenario_name: str | None = None, **options):
    """The scenario (its default if None) and its LinearParametrization of the nominal
    robot; ``options`` go to LinearParametrization."""
    scenario = load_scenario(robot) if scenario_name is None else load_scenario(robot, scenario_name)
    adaptation = scenario.adaptation
    return scenario, pa.LinearParametrization(scenario.nominal_robot(robot), adaptation.uncertain,
                                              inertia=adaptation.inertia, **options)


def benchmark_robot(name: str, budget: Budget) -> dict:
    """Every per-call timing, comparison and Pinocchio share of robots/<name>."""
    robot = pa.load_robot(name)
    data = robot.model.createData()
    closed = robot.create_data()
    rng = np.random.default_rng(0)
    q = robot.default_configuration()
    va = 0.2 * rng.standard_normal(robot.n_active)
    v = robot.velocity(q, va)
    tau = 0.01 * rng.standard_normal(robot.n_actuators)
    w, w_dot = rng.standard_normal((2, robot.n_active))
    plant = ClosedLoopPlant(robot)
    timings: dict[str, Timing | None] = dict.fromkeys(ROWS)

    # kinematics on the closed path of benchmarks/kinematics.py
    path = active_path(robot, q)
    configurations, qk = [], q
    for qa in path:
        qk = robot.forward_kinematics(qa, qk)
        configurations.append(qk)
    walk = {"q": configurations[-1], "k": 0}

    def forward():
        walk["k"] = (walk["k"] + 1) % PATH_POINTS
        walk["q"] = robot.forward_kinematics(path[walk["k"]], walk["q"])

    def cycle(function):
        counter = {"k": 0}

        def call():
            counter["k"] = (counter["k"] + 1) % PATH_POINTS
            function(configurations[counter["k"]])

        return call

    timings["fk"] = measure(forward, budget=budget)[0]
    timings["P"] = measure(cycle(robot.dependency_matrix), budget=budget)[0]
    timings["Pdot_w"] = measure(cycle(lambda qc: robot.dependency_matrix_time_variation(qc, va, w)), budget=budget)[0]
    if robot.task_dim:
        timings["J_T"] = measure(cycle(robot.task_jacobian), budget=budget)[0]

    # dynamics and plants
    timings["forward_dynamics"] = measure(lambda: dyn.forward_dynamics(robot, closed, q, va, tau), budget=budget)[0]
    # the plants in alternating runs, for their ratios
    plants = [lambda: plant.step_projected(q, va, tau, DT, v=v), lambda: plant.step(q, va, tau, DT)]
    baumgarte = BaumgartePlant(robot) if robot.closures else None
    if baumgarte is not None:
        plants.append(lambda: baumgarte.step(q, v, tau, DT))
    plant_timings = measure(*plants, budget=budget)
    timings["plant_step"], timings["plant_step_reduced"] = plant_timings[:2]
    plant_comparison = None
    if baumgarte is not None:
        timings["plant_step_baumgarte"] = plant_timings[2]
        q_b, v_b = baumgarte.step(q, v, tau, DT)
        q_d, va_d = plant.step_projected(q, va, tau, DT, v=v)
        plant_comparison = {
            "ratio_cpu": _ratio(timings["plant_step"], timings["plant_step_baumgarte"], "cpu"),
            "ratio_wall": _ratio(timings["plant_step"], timings["plant_step_baumgarte"], "wall"),
            "largest_difference": max(_largest((pin.difference(robot.model, q_b, q_d), 0.0)),
                                      _largest((v_b[robot.idx_v_active], va_d))),
        }
    timings["Y1_own"] = measure(lambda: rg.dynamic_regressor(robot, closed, q, v, w, w_dot), budget=budget)[0]

    # the scenario's parametrization, regressors and controllers
    scenario, par = scenario_parametrization(robot)
    evaluation = par.evaluate(q, v)
    timings["Y1_lifted_evaluated"] = measure(
        lambda: par.dynamic_regressor(q, v, w, w_dot, evaluation=evaluation, check=False), budget=budget
    )[0]
    timings["Y1_lifted"] = measure(lambda: par.dynamic_regressor(q, v, w, w_dot), budget=budget)[0]
    timings["Y7"] = measure(lambda: par.kinematic_regressor(q, va), budget=budget)[0]
    measurement = plant.measure(0.0, q, va)
    sample = scenario.reference.evaluate(0.0)
    controllers = {
        "step_backstepping": pa.AdaptiveBackstepping(par),
        "step_adaptive_jacobian": pa.AdaptiveJacobian(par),
        "step_computed_torque": pa.ComputedTorque(robot),
        "step_pd_gravity": pa.PDGravity(robot),
    }
    steps = {}
    for key, controller in controllers.items():
        controller.reset(robot, measurement, scenario.reference)
        steps[key] = lambda c=controller: c.compute(measurement, sample)
        timings[key] = measure(steps[key], budget=budget)[0]

    # optimised paths against the straightforward ones
    comparisons = []
    fast_state = ks.compute_state(robot, closed, q, v, check=True)
    slow_P, slow_Pdot = kinematics_oracle.dependency(robot, data, q, v)
    comparisons.append(_comparison(
        "P and Ṗ of a state",
        "kinematic_state.compute_state", lambda: ks.compute_state(robot, closed, q, v, check=True),
        "straightforward (oracle)", lambda: kinematics_oracle.dependency(robot, data, q, v),
        _largest((fast_state[0], slow_P), (fast_state[1], slow_Pdot)), budget,
    ))
    # the projection's residual check, after its placement pass (empty without closures)
    ks.compute_placements(robot, closed, q)
    pin.framesForwardKinematics(robot.model, data, q)
    comparisons.append(_comparison(
        "closure residual at placed frames",
        "closure_residual (views)", lambda: ks.closure_residual(robot, closed),
        "placements fetched", lambda: kinematics_oracle.placed_closure_residual(robot, data),
        _largest((ks.closure_residual(robot, closed), kinematics_oracle.placed_closure_residual(robot, data))),
        budget,
    ))
    slow_evaluation = lifting_oracle.evaluate(par, q, v)
    comparisons.append(_comparison(
        "lifting evaluation (all sample models)",
        "par.evaluate", lambda: par.evaluate(q, v),
        "oracle, per sample", lambda: lifting_oracle.evaluate(par, q, v),
        _largest((evaluation.P, slow_evaluation.P), (evaluation.Pdot, slow_evaluation.Pdot),
                 *(((evaluation.jacobian_basis, slow_evaluation.jacobian_basis),
                    (evaluation.jacobian_rate_basis, slow_evaluation.jacobian_rate_basis))
                   if evaluation.jacobian_basis is not None else ())), budget,
    ))
    straightforward = StraightforwardParametrization(par)
    comparisons.append(_comparison(
        "lifted base Y1 with its evaluation",
        "evaluate(check=False) + dynamic_regressor",
        lambda: par.dynamic_regressor(q, v, w, w_dot, evaluation=par.evaluate(q, v, check=False), check=False),
        "oracle evaluation + lifted regressor, base columns",
        lambda: straightforward.dynamic_regressor(q, v, w, w_dot),
        _relative(par.dynamic_regressor(q, v, w, w_dot), straightforward.dynamic_regressor(q, v, w, w_dot)), budget,
    ))
    # one Vandermonde system per row (fewer sample models) against one over all monomials
    _, full = scenario_parametrization(robot, row_supports=False)
    comparisons.append(_comparison(
        "lifted base Y1 with its evaluation: one system per row",
        "row_supports=True",
        lambda: par.dynamic_regressor(q, v, w, w_dot, evaluation=par.evaluate(q, v, check=False), check=False),
        "row_supports=False (a sample model per monomial)",
        lambda: full.dynamic_regressor(q, v, w, w_dot, evaluation=full.evaluate(q, v, check=False), check=False),
        _relative(par.dynamic_regressor(q, v, w, w_dot), full.dynamic_regressor(q, v, w, w_dot)), budget,
    ))
    w_r, a_r = slow_P @ w, slow_P @ w_dot + slow_Pdot @ w
    comparisons.append(_comparison(
        "Slotine–Li tree regressor (polarization)",
        "2 calls", lambda: rg.slotine_li_regressor(robot.model, data, q, v, w_r, a_r),
        "3 calls", lambda: regressor_oracle.slotine_li_regressor(robot.model, data, q, v, w_r, a_r),
        _relative(rg.slotine_li_regressor(robot.model, data, q, v, w_r, a_r),
                  regressor_oracle.slotine_li_regressor(robot.model, data, q, v, w_r, a_r)), budget,
    ))
    q_fast, va_fast = plant.step_projected(q, va, tau, DT, v=v)
    q_slow, va_slow = plant.step(q, va, tau, DT)
    comparisons.append({
        "label": "RK4 plant step (1 ms)", "fast": "step_projected", "straightforward": "step",
        "fast_timing": asdict(timings["plant_step"]), "straightforward_timing": asdict(timings["plant_step_reduced"]),
        "ratio_cpu": _ratio(timings["plant_step_reduced"], timings["plant_step"], "cpu"),
        "ratio_wall": _ratio(timings["plant_step_reduced"], timings["plant_step"], "wall"),
        "largest_difference": max(_largest((pin.difference(robot.model, q_slow, q_fast), 0.0)),
                                  _largest((va_fast, va_slow))),
    })
    q_oracle, va_oracle = plant_oracle.step_projected(plant, q, v, tau, DT)
    comparisons.append(_comparison(
        "RK4 plant step (1 ms), compiled", "compiled (parallel_adaptive.native)",
        lambda: plant.step_projected(q, va, tau, DT, v=v), "Python (oracle)",
        lambda: plant_oracle.step_projected(plant, q, v, tau, DT),
        max(_largest((pin.difference(robot.model, q_oracle, q_fast), 0.0)), _largest((va_fast, va_oracle))), budget,
    ))
    # the backstepping step against a controller on each slower parametrization
    fast_controller = controllers["step_backstepping"]
    for label, fast_name, slow_name, slower in (
        ("backstepping step", "evaluate(check=False), batched", "oracle, per sample", straightforward),
        ("backstepping step: one system per row", "row_supports=True", "row_supports=False", full),
    ):
        slow_controller = pa.AdaptiveBackstepping(slower)
        slow_controller.compiled = False  # the Python per-step code on the slower parametrization
        slow_controller.reset(robot, measurement, scenario.reference)
        comparisons.append(_comparison(
            label, fast_name, steps["step_backstepping"],
            slow_name, lambda c=slow_controller: c.compute(measurement, sample),
            _relative(fast_controller.compute(measurement, sample).tau,
                      slow_controller.compute(measurement, sample).tau), budget,
        ))

    # Pinocchio's share of each step
    shares = {}
    for key in ("step_backstepping", "step_adaptive_jacobian", "step_computed_torque", "step_pd_gravity",
                "plant_step"):
        call = steps.get(key) or (lambda: plant.step_projected(q, va, tau, DT, v=v))
        number = max(5, round(budget.repeat * budget.run_time / (timings[key].cpu_median * 1e-6)))
        shares[key] = pinocchio_share(call, number, step_us=timings[key].cpu_median)

    return {
        "robot": {"nv": robot.nv, "n_active": robot.n_active, "n_constraints": robot.n_constraints,
                  "task_dim": robot.task_dim, "scenario": scenario.name, "parametrization": repr(par)},
        "timings": {key: asdict(t) if t is not None else None for key, t in timings.items()},
        "comparisons": comparisons,
        "default_against_baumgarte": plant_comparison,
        "pinocchio_share": shares,
    }


# -- runs --------------------------------------------------------------------------------
def _five_bar_hanging(robot):
    """The five-bar hanging below its base (both elbows out), a start far from singularities."""
    return robot.forward_kinematics(np.radians([-100.0, -80.0]), q_guess=np.radians([-100.0, 70.0, -80.0, -70.0]))


def drift_run(duration: float) -> dict:
    """Closure drift of the plants over a zero-torque motion of the five-bar.

    From the hanging configuration with ``v_a = (0.5, −0.3)`` rad/s and no torque, the
    five-bar swings under gravity. Each plant integrates it with RK4 at 1 ms; the
    plants take their steps in turn (so that all see the same load of the machine)
    and the step alone is timed. Afterwards every state's closure residual
    ``max |constraint_residual|``, velocity residual ``max |A v|`` and energy error
    ``max |E − E0|`` (the motion conserves energy) are computed.
    """
    robot = pa.load_robot("five_bar")
    q0 = _five_bar_hanging(robot)
    va0 = np.array([0.5, -0.3])
    v0 = robot.velocity(q0, va0)
    tau = np.zeros(robot.n_active)
    n = int(round(duration / DT))
    plant = ClosedLoopPlant(robot)
    e0 = plant.energy(q0, v0)

    def default_step(state):
        q, va, v = state
        q, va = plant.step_projected(q, va, tau, DT, v=v)
        return q, va, None

    def baumgarte_step(baumgarte):
        def step(state):
            q, v = baumgarte.step(state[0], state[2], tau, DT)
            return q, None, v

        return step

    plants = {
        "default (step_projected)": default_step,
        f"constraintDynamics + Baumgarte (Kp = {BAUMGARTE_KP:g}, Kd = {BAUMGARTE_KD:g})":
            baumgarte_step(BaumgartePlant(robot, BAUMGARTE_KP, BAUMGARTE_KD)),
        "constraintDynamics, no correction": baumgarte_step(BaumgartePlant(robot, 0.0, 0.0)),
    }
    states = {name: [(q0, va0, v0)] for name in plants}
    cpu = dict.fromkeys(plants, 0.0)
    wall = dict.fromkeys(plants, 0.0)
    for _ in range(n):
        for name, step in plants.items():
            c0, w0 = time.process_time(), time.perf_counter()
            q, va, v = step(states[name][-1])
            wall[name] += time.perf_counter() - w0
            cpu[name] += time.process_time() - c0
            if v is None:
                v = robot.velocity(q, va)  # the measurement's v = P v_a, as simulate() passes it
            states[name].append((q, va, v))
    results = []
    for name, trajectory in states.items():
        results.append({
            "plant": name, "steps": n, "cpu_per_step_us": cpu[name] / n * 1e6, "wall_per_step_us": wall[name] / n * 1e6,
            "closure_residual": max(float(np.max(np.abs(robot.constraint_residual(q)))) for q, _, _ in trajectory),
            "velocity_residual": max(float(np.max(np.abs(robot.constraint_jacobian(q) @ v))) for q, _, v in trajectory),
            "energy_error": max(abs(plant.energy(q, v) - e0) for q, _, v in trajectory),
        })
    return {"duration": duration, "dt": DT, "start_v_active": va0.tolist(), "plants": results}


def closed_loop_run(duration: float, repeat: int = 3) -> dict:
    """Wall and CPU time of the five-bar's set point under backstepping, as ``simulate``
    runs it: medians over ``repeat`` runs (one run is one sample of a machine whose
    speed moves), each run's times kept in ``cpu_runs_s`` and ``wall_runs_s``."""
    robot = pa.load_robot("five_bar")
    scenario, par = scenario_parametrization(robot, "setpoint")
    q0 = scenario.initial_configuration(robot)
    walls, cpus = [], []
    for _ in range(repeat):
        controller = pa.AdaptiveBackstepping(par)
        c0, w0 = time.process_time(), time.perf_counter()
        result = pa.simulate(robot, controller, scenario.reference, duration=duration, dt=DT, q0=q0, progress=False)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    steps = int(round(duration / DT))
    residual = max(float(np.max(np.abs(robot.constraint_residual(q)))) for q in result.q)
    return {
        "robot": "five_bar", "scenario": scenario.name, "controller": controller.name, "duration": duration,
        "dt": DT, "control_period": DT, "status": result.status, "repeat": repeat, "wall_s": wall, "cpu_s": cpu,
        "wall_runs_s": walls, "cpu_runs_s": cpus,
        "real_time_factor_wall": duration / wall, "real_time_factor_cpu": duration / cpu,
        "wall_per_step_us": wall / steps * 1e6, "cpu_per_step_us": cpu / steps * 1e6,
        "final_error": float(np.linalg.norm(result.x[-1] - scenario.reference.evaluate(duration).position)),
        "closure_residual": residual,
    }


def step_ratios(names, budget: Budget) -> dict:
    """Backstepping step and default plant step of each robot against the five-bar's, in alternating runs.

    Robots timed one after the other can meet different speeds of a shared machine;
    here run 1 of each call, then run 2 of each, …, and each ratio is the median of
    the per-run ratios. The plant step is the default one at dt = 1 ms
    (``ClosedLoopPlant.step_projected``; a robot with locked idle motions takes the
    reduced step there).
    """
    calls, plants = {}, {}
    for name in ["five_bar"] + [n for n in names if n != "five_bar"]:
        robot = pa.load_robot(name)
        q = robot.default_configuration()
        rng = np.random.default_rng(0)
        v_active = 0.2 * rng.standard_normal(robot.n_active)
        tau = 0.01 * rng.standard_normal(robot.n_actuators)
        scenario, parametrization = scenario_parametrization(robot)
        plant = ClosedLoopPlant(robot)
        measurement = plant.measure(0.0, q, v_active)
        sample = scenario.reference.evaluate(0.0)
        controller = pa.AdaptiveBackstepping(parametrization)
        controller.reset(robot, measurement, scenario.reference)
        calls[name] = lambda c=controller, m=measurement, s=sample: c.compute(m, s)
        plants[name] = (lambda p=plant, m=measurement, va=v_active, t=tau:
                        p.step_projected(m.q, va, t, DT, v=m.v))
    timed = measure(*calls.values(), *plants.values(), budget=budget)
    steps = dict(zip(calls, timed[:len(calls)], strict=True))
    plant_steps = dict(zip(plants, timed[len(calls):], strict=True))
    five, five_plant = steps["five_bar"], plant_steps["five_bar"]
    return {name: {"ratio_cpu": _ratio(timing, five, "cpu"), "cpu_median": timing.cpu_median,
                   "five_bar_cpu_median": five.cpu_median,
                   "plant_ratio_cpu": _ratio(plant_steps[name], five_plant, "cpu"),
                   "plant_cpu_median": plant_steps[name].cpu_median,
                   "five_bar_plant_cpu_median": five_plant.cpu_median}
            for name, timing in steps.items() if name != "five_bar"}


#: Largest ratio of a robot's backstepping step to the five-bar's (and of its plant step).
RATIO_TARGETS = {"three_rrr": 3.0, "delta": 3.0, "stewart": 6.0}
PLANT_RATIO_TARGETS = {"stewart": 6.0}


def evaluate_targets(robots: dict, drift: dict | None, run: dict | None, ratios: dict | None = None) -> list[dict]:
    """The issue's targets and the measured values (CPU medians).

    The ratios of the other robots' steps to the five-bar's come from ``ratios``
    (alternating runs, :func:`step_ratios`) when given, else from the per-robot tables.
    """
    targets = []

    def add(name, limit, value, unit, ok):
        targets.append({"target": name, "limit": limit, "value": value, "unit": unit,
                        "met": None if value is None else bool(ok)})

    five = robots.get("five_bar")
    if five is not None:
        step = five["timings"]["step_backstepping"]["cpu_median"]
        plant = five["timings"]["plant_step"]["cpu_median"]
        add("five-bar backstepping step (compiled)", "≤ 20 µs", step, "µs", step <= 20.0)
        add("five-bar RK4 plant step", "≤ 15 µs", plant, "µs", plant <= 15.0)
        for other, limit in RATIO_TARGETS.items():
            if ratios and other in ratios:
                ratio = ratios[other]["ratio_cpu"]
                add(f"{other} backstepping step / five-bar's (alternating runs)", f"≤ {limit:g}", ratio, "×",
                    ratio <= limit)
                if other in PLANT_RATIO_TARGETS:
                    ratio, plant_limit = ratios[other]["plant_ratio_cpu"], PLANT_RATIO_TARGETS[other]
                    add(f"{other} RK4 plant step / five-bar's (alternating runs)", f"≤ {plant_limit:g}", ratio, "×",
                        ratio <= plant_limit)
            elif other in robots:
                ratio = robots[other]["timings"]["step_backstepping"]["cpu_median"] / step
                add(f"{other} backstepping step / five-bar's", f"≤ {limit:g}", ratio, "×", ratio <= limit)
                if other in PLANT_RATIO_TARGETS:
                    ratio = robots[other]["timings"]["plant_step"]["cpu_median"] / plant
                    plant_limit = PLANT_RATIO_TARGETS[other]
                    add(f"{other} RK4 plant step / five-bar's", f"≤ {plant_limit:g}", ratio, "×",
                        ratio <= plant_limit)
    if drift is not None:
        swing = drift["plants"][0]["cpu_per_step_us"]
        add(f"five-bar RK4 plant step, mean over the {drift['duration']:g} s swing", "≤ 80 µs", swing, "µs",
            swing <= 80.0)
        residual = drift["plants"][0]["closure_residual"]
        add(f"closure of the default plant over {drift['duration']:g} s", "≤ 1e-10", residual, "", residual <= 1e-10)
    if run is not None:
        add(f"{run['duration']:g} s closed-loop run, CPU time", "≤ 0.5 s (RTF ≥ 20)", run["cpu_s"], "s",
            run["cpu_s"] <= 0.05 * run["duration"])
        add(f"{run['duration']:g} s closed-loop run, wall time", "≤ 0.5 s (RTF ≥ 20)", run["wall_s"], "s",
            run["wall_s"] <= 0.05 * run["duration"])
    return targets


# -- output ------------------------------------------------------------------------------
def speed_probe(repeat: int = 9) -> float:
    """CPU µs of a fixed mix of small NumPy operations and Pinocchio calls, median.

    The mix does not use this project (Pinocchio's sample manipulator, 4×4 arrays),
    so it measures the machine: on a shared machine its time moves with the load of
    other tenants, and the ratio of a step's time to it compares runs taken at
    different moments.
    """
    model = pin.buildSampleModelManipulator()
    data = model.createData()
    q, v, a = pin.neutral(model), np.full(model.nv, 0.1), np.full(model.nv, 0.2)
    M = np.eye(4) + 0.1
    x = np.ones(4)

    def mix():
        for _ in range(5):
            pin.rnea(model, data, q, v, a)
        y = x
        for _ in range(10):
            y = M @ y - 0.5 * x
        return y

    return measure(mix, budget=Budget(repeat=repeat, run_time=0.02))[0].cpu_median


def environment() -> dict:
    """The machine, its load and the versions the timings were taken with."""
    env = kinematics_environment()
    env["load_average_start"] = list(os.getloadavg())
    env["speed_probe_start_us"] = speed_probe()
    return env


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 runs of 10 ms per measurement (default: 9 of 40 ms)")
    parser.add_argument("--repeat", type=int, help="timed runs per measurement")
    parser.add_argument("--run-time", type=float, help="seconds per timed run")
    parser.add_argument("--robots", nargs="+", metavar="NAME",
                        help="robots to time (default: every robot with scenarios)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds of the runs (default: 10)")
    parser.add_argument("--no-runs", action="store_true", help="skip the drift and closed-loop runs")
    parser.add_argument("--no-profile", action="store_true", help="skip the cProfile of the five-bar's steps")
    parser.add_argument("--json", type=Path, default=DEFAULT_JSON,
                        help=f"output file (default: {DEFAULT_JSON.relative_to(ROOT)})")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    budget = Budget(repeat=args.repeat or (3 if args.quick else 9),
                    run_time=args.run_time or (0.01 if args.quick else 0.04))
    if budget.repeat < 1 or budget.run_time <= 0 or args.duration <= 0:
        print("error: --repeat, --run-time and --duration must be positive", file=sys.stderr)
        return 2
    names = args.robots or [n for n in discover_robots() if scenario_names(pa.load_robot(n))]
    env = environment()
    commit = (env["git"]["commit"] or "?")[:7] + (" with modified files" if env["git"]["dirty"] else "")
    print(f"{env['platform']}, {env['cpu_count']} CPUs, Python {env['python']}, Pinocchio {env['pinocchio']}, "
          f"NumPy {env['numpy']}; commit {commit}")
    print(f"The machine is shared: load average {format_load(env['load_average_start'])} (1, 5, 15 min) at the start. "
          "Targets are judged on CPU time (time.process_time); wall times include waits for a core.")
    print(f"Speed probe (a fixed mix of small NumPy operations and Pinocchio calls, see speed_probe): "
          f"{env['speed_probe_start_us']:.1f} µs CPU at the start.")
    print(f"Each measurement: {budget.repeat} runs of about {1e3 * budget.run_time:g} ms after a warm-up; medians.\n")
    started = time.perf_counter()
    report = {"benchmark": "run", "settings": {"repeat": budget.repeat, "run_time_s": budget.run_time, "dt": DT,
                                              "baumgarte": {"kp": BAUMGARTE_KP, "kd": BAUMGARTE_KD},
                                              "unit": "microseconds per call"},
              "environment": env, "robots": {}}
    for name in names:
        t0 = time.perf_counter()
        report["robots"][name] = benchmark_robot(name, budget)
        print(f"  {name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    if not args.no_runs:
        report["drift"] = drift_run(args.duration)
        report["closed_loop_run"] = closed_loop_run(args.duration)
        print(f"  runs: done at {time.perf_counter() - started:.0f} s", file=sys.stderr)
    if not args.no_profile:
        report["profile"] = profile_five_bar(number=60 if args.quick else 180)
    others = [n for n in names if n != "five_bar"]
    if "five_bar" in names and others:
        report["step_ratios"] = step_ratios(others, budget)
    report["targets"] = evaluate_targets(report["robots"], report.get("drift"), report.get("closed_loop_run"),
                                         report.get("step_ratios"))
    env["load_average_end"] = list(os.getloadavg())
    env["speed_probe_end_us"] = speed_probe()
    env["elapsed_s"] = time.perf_counter() - started
    print(format_tables(report))
    print(f"Load average {format_load(env['load_average_end'])} and speed probe {env['speed_probe_end_us']:.1f} µs "
          f"at the end; {env['elapsed_s']:.0f} s in all.")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2, default=float) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
