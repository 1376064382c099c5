"""Robustness campaigns: seeds, draws, resuming, failures, spec errors, executors, report.

Every run simulates 0.05 s of the five-bar's set point, so a campaign of a few runs
takes seconds; the executors are compared bit for bit on the CSV values.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib.util
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.cli import main
from parallel_adaptive.controllers.faults import ActuatorFault
from parallel_adaptive.experiments import campaigns
from parallel_adaptive.experiments.campaigns import (
    CampaignFolderError,
    CampaignSpecError,
    ExecutorError,
    make_spec,
    run_campaign,
    run_seed,
    simulate_run,
)

DURATION = 0.05  # [s] of simulated time per run
#: Every kind of draw: lengths and masses, noise, a fault at a drawn time, a drawn torque limit.
FULL = dict(perturb="lengths=0.05,masses=0.1", noise="q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4",
            fault="t=0.01..0.03,gain=0.5,joint=A", torque_limit="1.5..3")
CONTROLLERS = ("backstepping", "adaptive-jacobian:projection=0.5")
HAS_DASK = importlib.util.find_spec("distributed") is not None


def _campaign(runs=2, controllers=CONTROLLERS, executor="serial", **options):
    settings = dict(FULL, duration=DURATION, seed=7, progress=False, executor=executor)
    settings.update(options)
    return run_campaign("five_bar", runs, controllers, **settings)


def _values(rows):
    """Rows without the wall time (the only column that may differ between executions)."""
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


def _same_bits(rows_a, rows_b) -> None:
    """Equal rows, floats compared bit for bit (NaN equal to NaN)."""
    assert len(rows_a) == len(rows_b)
    for a, b in zip(_values(rows_a), _values(rows_b), strict=True):
        assert a.keys() == b.keys()
        for key in a:
            if isinstance(a[key], float):
                assert np.float64(a[key]).tobytes() == np.float64(b[key]).tobytes(), (key, a[key], b[key])
            else:
                assert a[key] == b[key], key


@pytest.fixture(scope="module")
def serial_rows():
    """The reference campaign: 2 draws x 2 controllers in this process."""
    return _campaign().rows


# -- seeds and draws ------------------------------------------------------------------
def test_run_seed_is_seed_sequence_of_campaign_seed_and_run_id():
    expected = np.random.SeedSequence(7, spawn_key=(3,)).generate_state(1, np.uint64)[0]
    assert run_seed(7, 3) == int(expected)
    assert len({run_seed(7, i) for i in range(50)}) == 50
    assert run_seed(7, 3) != run_seed(8, 3)


def test_rows_hold_run_seed_draws_status_and_metrics(serial_rows):
    assert [(row["run"], row["controller"]) for row in serial_rows] == [
        (0, CONTROLLERS[0]), (0, CONTROLLERS[1]), (1, CONTROLLERS[0]), (1, CONTROLLERS[1])]
    for row in serial_rows:
        assert row["seed"] == run_seed(7, row["run"])
        assert row["status"] == "completed" and row["reason"] == ""
        assert 0.01 <= row["fault_time"] <= 0.03 and row["fault_gain"] == 0.5
        assert 1.5 <= row["torque_limit"] <= 3.0
        assert math.isclose(row["duration"], DURATION)
        assert row["success"] == (row["final_error"] < 1e-3)
        assert row["peak_torque_all"] <= row["torque_limit"] + 1e-12
        assert row["theta1_max_ratio"] >= 1.0 and row["theta7_max_ratio"] >= 1.0  # t = 0 is in the max
        assert row["theta1_max_drift"] > 0.0
    # both controllers see the same robot, fault and limit on the same run
    for a, b in zip(serial_rows[::2], serial_rows[1::2], strict=True):
        drawn = [k for k in a if k.startswith(("length_", "mass_", "fault_", "torque_limit"))]
        assert {k: a[k] for k in drawn} == {k: b[k] for k in drawn}


def test_draws_stay_within_their_widths_and_named_widths_override():
    spec = make_spec("five_bar", 1, perturb="lengths=0.05,masses=0.1,l0=0,AB=0.5", duration=DURATION)
    base = pa.load_robot("five_bar", parameters="nominal")
    for run_id in range(20):
        draw = campaigns.draw_run(spec, base, run_seed(0, run_id))
        assert draw.lengths["l0"] == base.parameters["l0"]
        for name in ("l11", "l12", "l21", "l22"):
            assert abs(draw.lengths[name] / base.parameters[name] - 1) <= 0.05
        for link in ("BC", "CD", "DE"):
            assert abs(draw.masses[link] / base.masses[link] - 1) <= 0.1
        assert abs(draw.masses["AB"] / base.masses["AB"] - 1) <= 0.5


def test_same_seed_same_rows_and_each_run_reproducible_alone(serial_rows):
    _same_bits(_campaign().rows, serial_rows)
    spec = make_spec("five_bar", 2, CONTROLLERS, duration=DURATION, seed=7, **FULL)
    row, result = simulate_run(spec, 1, CONTROLLERS[1])
    _same_bits([row], [serial_rows[3]])
    assert result.completed and result.meta["controller_settings"]["fault"]["gains"] == {"A": 0.5}
    other = _campaign(seed=8).rows
    assert other[0]["length_l11"] != serial_rows[0]["length_l11"]


def test_runs_share_one_parametrization_and_give_the_bits_of_their_own(serial_rows, monkeypatch):
    """The runs of a thread reuse the controllers' parametrization (one nominal model): the same rows
    as runs that each build their own."""
    from parallel_adaptive.experiments.campaigns import runner

    cache = runner._parametrizations()
    cache.clear()
    _same_bits(_campaign().rows, serial_rows)
    assert len(cache) == 1  # both controllers, every run: one model, one set of uncertain lengths
    monkeypatch.setattr(runner, "_parametrizations", lambda: {})
    _same_bits(_campaign().rows, serial_rows)


# -- executors ------------------------------------------------------------------------
def test_local_process_pool_gives_the_same_bits(serial_rows):
    result = _campaign(executor="local", workers=2)
    assert result.executor == "local pool of 2 processes"
    _same_bits(result.rows, serial_rows)


def test_any_concurrent_futures_executor_works(serial_rows):
    with cf.ThreadPoolExecutor(max_workers=1) as executor:
        result = _campaign(executor=executor)
    assert result.executor == "ThreadPoolExecutor"
    _same_bits(result.rows, serial_rows)


@pytest.mark.skipif(not HAS_DASK, reason="dask.distributed is not installed (pip install '.[dask]')")
def test_dask_cluster_gives_the_same_bits(serial_rows):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        result = _campaign(executor="dask://" + address[len("tcp://"):])
        with Client(cluster, set_as_default=False) as client:
            through_client = _campaign(runs=1, executor=client)
    assert result.executor.startswith(f"Dask cluster at {address} (2 workers")
    _same_bits(result.rows, serial_rows)
    assert through_client.executor == f"Dask cluster at {address}"
    _same_bits(through_client.rows, serial_rows[:2])


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.skipif(not HAS_DASK, reason="dask.distributed is not installed (pip install '.[dask]')")
def test_unreachable_scheduler_fails_fast_naming_the_address():
    port = _free_port()
    with pytest.raises(ExecutorError, match=re.escape(f"no Dask scheduler answered at tcp://127.0.0.1:{port} "
                                                      "within 1 s")) as caught:
        _campaign(runs=1, executor=f"dask://127.0.0.1:{port}", connect_timeout=1.0)
    assert caught.value.address == f"tcp://127.0.0.1:{port}"


class _LosingExecutor(cf.ThreadPoolExecutor):
    """An executor that loses the runs of draw 1 (as a crashed worker would)."""

    def submit(self, fn, *args, **kwargs):
        if args[1] == 1:
            future = cf.Future()
            future.set_exception(cf.process.BrokenProcessPool("worker died"))
            return future
        return super().submit(fn, *args, **kwargs)


def test_runs_lost_by_the_executor_are_not_recorded_and_are_done_on_resume(tmp_path, serial_rows):
    with _LosingExecutor(max_workers=1) as executor, pytest.raises(
            ExecutorError, match=r"^2 run\(s\) were not done because the executor failed .*worker died\); the 2 "
            r"finished ones are kept in .*runs.csv: run the same campaign again to do the rest$"):
        _campaign(executor=executor, out_dir=tmp_path)
    result = _campaign(out_dir=tmp_path)
    assert (result.executed, result.skipped) == (2, 2)
    _same_bits(result.rows, serial_rows)


# -- nothing lost: resume, interruption, failures ---------------------------------------
def test_resume_skips_finished_runs_and_completes_the_rest(tmp_path, serial_rows):
    first = _campaign(runs=1, out_dir=tmp_path)
    assert (first.executed, first.skipped) == (2, 0)
    second = _campaign(runs=2, out_dir=tmp_path)
    assert (second.executed, second.skipped) == (2, 2)
    _same_bits(second.rows, serial_rows)
    again = _campaign(runs=2, out_dir=tmp_path)
    assert (again.executed, again.skipped) == (0, 4)
    assert json.loads((tmp_path / "campaign.json").read_text())["spec"]["runs"] == 2


def test_interrupted_campaign_keeps_finished_rows_and_resumes(tmp_path, monkeypatch, serial_rows):
    calls = []

    def interrupted(spec, run_id, label, *args):
        if calls:
            raise KeyboardInterrupt
        calls.append(run_id)
        return campaigns.run_one(spec, run_id, label, *args)

    monkeypatch.setattr("parallel_adaptive.experiments.campaigns.run.run_one", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _campaign(out_dir=tmp_path)
    assert len((tmp_path / "runs.csv").read_text().splitlines()) == 2  # header + the finished run
    monkeypatch.undo()
    result = _campaign(out_dir=tmp_path)
    assert (result.executed, result.skipped) == (3, 1)
    _same_bits(result.rows, serial_rows)


def test_a_torn_last_line_is_run_again(tmp_path, serial_rows):
    _campaign(out_dir=tmp_path)
    path = tmp_path / "runs.csv"
    text = path.read_text()
    path.write_text(text[: len(text) - len(text.splitlines()[-1]) // 2 - 1])
    result = _campaign(out_dir=tmp_path)
    assert (result.executed, result.skipped) == (1, 3)
    _same_bits(result.rows, serial_rows)


def test_failed_runs_are_recorded_with_their_reason_and_the_campaign_goes_on(tmp_path):
    # l0 off by up to 99 %: the draws with a long base (runs 0 and 3 of seed 0) cannot assemble
    result = run_campaign("five_bar", 4, "backstepping", perturb="lengths=0,l0=0.99", duration=DURATION,
                          executor="serial", progress=False, out_dir=tmp_path)
    assert [row["run"] for row in result.rows] == [0, 1, 2, 3]
    failed = result.failures()
    assert [row["run"] for row in failed if row["length_l0"] > 0.15] == [0, 3]
    for row in failed:
        assert not row["success"] and math.isnan(row["rms_error"])
        assert re.match(r"^(building the drawn robot|assembling the start|simulation): \w+Error: ", row["reason"])
    for row in result.rows:
        if row["length_l0"] > 0.15:
            assert row["status"] == "assembly_failed"
            assert row["reason"].startswith("building the drawn robot: ConvergenceError: forward kinematics of "
                                            "'five_bar' did not converge")
    report = (tmp_path / "report.md").read_text()
    assert f"| backstepping | 4 | 0 (0 %) | {4 - len(failed)} |" in report
    assert "| 0 | backstepping | " in report.split("## Failed runs")[1]


def test_a_huge_fault_stops_the_run_and_is_recorded():
    result = run_campaign("five_bar", 1, "backstepping", fault="t=0,gain=1000", duration=DURATION,
                          executor="serial", progress=False)
    row = result.rows[0]
    assert row["status"] in ("assembly_failed", "singularity", "diverged")
    assert row["reason"].startswith("t = ") and not row["success"]
    assert math.isfinite(row["rms_error"])  # metrics of the samples recorded up to the stop


def test_a_folder_of_another_campaign_is_refused(tmp_path):
    _campaign(runs=1, controllers="backstepping", out_dir=tmp_path)
    message = (f"{tmp_path} holds a different campaign (perturb: 'lengths=0.1' here, 'lengths=0.05,masses=0.1' "
               "there; seed: 8 here, 7 there); choose another output folder or repeat that campaign's options to "
               "resume it")
    with pytest.raises(CampaignFolderError, match=f"^{re.escape(message)}$") as caught:
        _campaign(runs=1, controllers="backstepping", out_dir=tmp_path, perturb="lengths=0.1", seed=8)
    assert caught.value.differences["seed"] == (8, 7)
    orphan = tmp_path / "orphan"
    orphan.mkdir()
    (orphan / "runs.csv").write_text("run,controller\n")
    with pytest.raises(CampaignFolderError, match="holds a runs.csv but no campaign.json"):
        _campaign(runs=1, out_dir=orphan)


# -- spec errors ----------------------------------------------------------------------
@pytest.mark.parametrize(("options", "message"), [
    ({"perturb": "lengths"}, "perturb 'lengths': 'lengths' is not key=value; syntax: lengths=0.05,masses=0.1"),
    ({"perturb": "lengths=abc"}, "perturb 'lengths=abc': lengths must be a number >= 0 and < 1, got 'abc'"),
    ({"perturb": "lengths=1.5"}, "perturb 'lengths=1.5': lengths must be a number >= 0 and < 1, got '1.5'"),
    ({"perturb": "lengths=0.1,lengths=0.2"}, "perturb 'lengths=0.1,lengths=0.2': 'lengths' is given twice"),
    ({"perturb": "l9=0.1"}, "perturb 'l9=0.1': 'l9' is neither 'lengths', 'masses', a length nor a link of "
                            "five_bar; lengths: l11, l12, l21, l22, l0; links: AB, BC, DE, CD"),
    ({"noise": "q=1e-4,w=1"}, "noise 'q=1e-4,w=1': unknown signal 'w'; syntax: q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4"),
    ({"noise": "q=-1"}, "noise 'q=-1': q must be a number >= 0, got '-1'"),
    ({"fault": "gain=0.5"}, "fault 'gain=0.5': give both t and gain; syntax: t=5,gain=0.5[,joint=A[+E]]"),
    ({"fault": "t=1,gain=0.5,joint=C"}, "fault 't=1,gain=0.5,joint=C': 'C' is not an actuated joint of five_bar; "
                                        "actuated joints are: A, E"),
    ({"fault": "t=2..1,gain=0.5"}, "fault 't=2..1,gain=0.5': the range of t has LOW > HIGH"),
    ({"fault": "t=1,gain=0.5,when=3"}, "fault 't=1,gain=0.5,when=3': unknown key(s) ['when']"),
    ({"torque_limit": "0"}, "torque_limit '0': the limit must be a number > 0, got '0'; syntax: 2.0 or LOW..HIGH"),
    ({"torque_limit": "strong"}, "torque_limit 'strong': the limit must be a number > 0, got 'strong'"),
    ({"controllers": "lqr"}, "controller 'lqr': unknown controller 'lqr'; syntax: NAME[:option=value,...]"),
    ({"controllers": "backstepping:gain=2"}, "controller 'backstepping:gain=2': backstepping has no option 'gain'; "
                                             "its options are: k1, k2, beta1, beta2, projection, jacobian_tolerance"),
    ({"controllers": ["backstepping", "backstepping"]}, "controller ['backstepping', 'backstepping']: give one or "
                                                        "more distinct controllers"),
    ({"runs": 0}, "runs 0: must be an integer >= 1"),
])
def test_malformed_specs_raise_clear_errors(options, message):
    settings = dict(runs=1, controllers="backstepping", duration=DURATION, progress=False, executor="serial")
    settings.update(options)
    with pytest.raises(CampaignSpecError, match=f"^{re.escape(message)}"):
        run_campaign("five_bar", settings.pop("runs"), settings.pop("controllers"), **settings)


def test_spec_errors_are_in_the_library_family():
    assert issubclass(CampaignSpecError, pa.InvalidInputError)
    assert issubclass(CampaignFolderError, pa.ParallelAdaptiveError)
    assert issubclass(ExecutorError, pa.ParallelAdaptiveError)


def test_spec_round_trips_through_campaign_json_text():
    spec = make_spec("five_bar", 3, CONTROLLERS, duration=DURATION, seed=4, **FULL)
    assert campaigns.CampaignSpec.from_dict(spec.to_dict()) == spec
    assert spec.to_dict()["noise"] == "q=0.0001,v=0.001,x=1e-05,x_dot=0.0001"
    assert spec.to_dict()["fault"] == "t=0.01..0.03,gain=0.5,joint=A"


# -- actuator fault -------------------------------------------------------------------
def test_actuator_fault_scales_the_delivered_torque_from_its_time_on():
    robot = pa.load_robot("five_bar")
    reference = pa.SetPoint([0.1, 0.28])

    def run(controller):
        return pa.simulate(robot, controller, reference, 0.02, 1e-3, progress=False)

    healthy = run(pa.PDGravity(robot))
    faulty = run(ActuatorFault(pa.PDGravity(robot), time=0.01, gains={"E": 0.25}))
    before = healthy.t < 0.01 - 1e-12
    np.testing.assert_array_equal(faulty.tau[before], healthy.tau[before])
    first = int(np.flatnonzero(~before)[0])  # same state as the healthy run, so gain x its command
    np.testing.assert_array_equal(faulty.tau[first], healthy.tau[first] * np.array([1.0, 0.25]))
    assert faulty.meta["controller_settings"]["fault"] == {"time": 0.01, "gains": {"E": 0.25}}
    with pytest.raises(pa.NameNotFoundError, match='Actuated joint "B" is not in five_bar'):
        run(ActuatorFault(pa.PDGravity(robot), time=0.0, gains={"B": 0.5}))
    with pytest.raises(pa.InvalidInputError, match=r"fault gains must be finite numbers >= 0, got \[-1.0\]"):
        ActuatorFault(pa.PDGravity(robot), time=0.0, gains=-1)


# -- report and command line ------------------------------------------------------------
def test_report_and_figures(tmp_path):
    result = _campaign(out_dir=tmp_path)
    text = result.report.read_text()
    for heading in ("# Campaign: five_bar / setpoint", "## Outcomes", "## Distributions", "## Paired comparison",
                    "## Failed runs"):
        assert heading in text
    assert f"| {CONTROLLERS[0]} vs {CONTROLLERS[1]} | 2 |" in text
    names = {path.name for path in result.figures}
    assert names == {"success_rate.png", "settling_time.png", "rms_error.png", "peak_torque.png",
                     "parameter_errors.png", "paired_rms_error.png"}
    for path in result.figures:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"]({path.name})" in text


def test_campaign_command(tmp_path, capsys):
    out = tmp_path / "campaign"
    argv = ["campaign", "five_bar", "--runs", "1", "--controller", "backstepping", "adaptive-jacobian",
            "--perturb", "lengths=0.05", "--noise", "x=1e-5", "--fault", "t=0.02,gain=0.5", "--torque-limit", "2",
            "--duration", str(DURATION), "--executor", "serial", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "written to" in printed and "2 runs executed, 0 already done" in printed
    assert {p.name for p in out.iterdir()} >= {"campaign.json", "runs.csv", "report.md", "success_rate.png"}
    assert main(argv) == 0
    assert "0 runs executed, 2 already done" in capsys.readouterr().out


@pytest.mark.parametrize(("option", "value", "start"), [
    ("--perturb", "lengths=0.1,x", "error: perturb 'lengths=0.1,x': 'x' is not key=value"),
    ("--noise", "q=big", "error: noise 'q=big': q must be a number >= 0, got 'big'"),
    ("--fault", "t=5,gain=0.5,joint=Z", "error: fault 't=5,gain=0.5,joint=Z': 'Z' is not an actuated joint"),
    ("--torque-limit", "-2", "error: torque_limit '-2': the limit must be a number > 0"),
    ("--executor", "ray://127.0.0.1:1", "error: unknown executor 'ray://127.0.0.1:1'"),
])
def test_command_errors_are_one_line_and_exit_2(tmp_path, capsys, option, value, start):
    argv = ["campaign", "five_bar", "--runs", "1", "--duration", str(DURATION), option, value, "--out",
            str(tmp_path / "out"), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(start) and err.count("\n") == 1


# -- workers --------------------------------------------------------------------------
@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_workers_must_be_a_positive_integer(tmp_path, workers):
    message = (f"workers {workers!r}: must be an integer >= 1, the processes of the local pool (leave it out for "
               "one per core)")
    with pytest.raises(CampaignSpecError, match=f"^{re.escape(message)}$"):
        _campaign(runs=1, executor="local", workers=workers, out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("value", "shown"), [("0", "0"), ("-2", "-2"), ("1.5", "'1.5'"), ("many", "'many'")])
def test_command_refuses_bad_workers_in_one_line(tmp_path, capsys, value, shown):
    argv = ["campaign", "five_bar", "--runs", "1", "--duration", str(DURATION), "--workers", value, "--out",
            str(tmp_path / "out"), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == (f"error: workers {shown}: must be an integer >= 1, the processes of the local pool (leave it out "
                   "for one per core)\n")
    assert not (tmp_path / "out").exists()


# -- pool workers never outlive the campaign ---------------------------------------------
def _stat(pid: int) -> list[str] | None:
    """Fields of /proc/PID/stat after the command name (state, ppid, ...), None if gone."""
    try:
        text = open(f"/proc/{pid}/stat").read()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()


def _children(parent: int) -> dict[int, str]:
    """Child processes of ``parent``, with their start times (to tell a reused pid)."""
    found = {}
    for entry in os.listdir("/proc"):
        fields = _stat(int(entry)) if entry.isdigit() else None
        if fields is not None and int(fields[1]) == parent:
            found[int(entry)] = fields[19]
    return found


def _running(processes: dict[int, str]) -> list[int]:
    """Those of ``processes`` still running (an unreaped zombie has exited)."""
    alive = []
    for pid, start in processes.items():
        fields = _stat(pid)
        if fields is not None and fields[19] == start and fields[0] != "Z":
            alive.append(pid)
    return alive


def _wait_for(condition, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


_KILLED_CAMPAIGN = """
import multiprocessing, sys, time
from parallel_adaptive.experiments.campaigns import run_campaign
from parallel_adaptive.experiments.campaigns.executors import watch_parent

def polling_child(parent, ready):
    watch_parent(parent, use_prctl=False)  # the watch thread alone, as where prctl is not available
    open(ready, "w").close()
    time.sleep(600)

if __name__ == "__main__":
    out, ready = sys.argv[1:]
    multiprocessing.get_context("spawn").Process(target=polling_child, args=(multiprocessing.current_process().pid,
                                                                             ready)).start()
    run_campaign("five_bar", 1000, "backstepping", duration=0.05, executor="local", workers=1, progress=False,
                 report=False, out_dir=out)
"""


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_pool_workers_exit_when_the_campaign_process_is_killed(tmp_path):
    out, ready, script = tmp_path / "out", tmp_path / "ready", tmp_path / "campaign.py"
    script.write_text(_KILLED_CAMPAIGN)
    # the package under test, not another installed copy
    environment = dict(os.environ, PYTHONPATH=str(Path(pa.__file__).resolve().parents[1]))
    main_process = subprocess.Popen([sys.executable, str(script), str(out), str(ready)], env=environment,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children = {}
    try:
        # a worker has finished a run (the pool is up and busy) and the polling child watches
        rows = out / "runs.csv"
        assert _wait_for(lambda: ready.exists() and rows.exists() and len(rows.read_text().splitlines()) >= 2, 120)
        children = _children(main_process.pid)
        assert len(children) >= 2  # the worker and the polling child (and the semaphore tracker)
        main_process.kill()  # SIGKILL: no chance to clean up
        main_process.wait()
        assert _wait_for(lambda: not _running(children), 30), f"still running: {_running(children)}"
    finally:
        if main_process.poll() is None:
            main_process.kill()
            main_process.wait()
        for pid in _running(children):
            os.kill(pid, signal.SIGKILL)


# -- run timeout ----------------------------------------------------------------------
def test_a_run_past_its_timeout_is_stopped_in_its_simulation_and_recorded(tmp_path, capsys):
    # 300 s of simulated time take far longer than 0.5 s of wall time: the run hangs, and is stopped (a controller
    # without adaptation, so that the run surely reaches its simulation within the 0.5 s)
    out = tmp_path / "out"
    argv = ["campaign", "five_bar", "--runs", "1", "--controller", "pd-gravity", "--duration", "300", "--run-timeout",
            "0.5", "--executor", "serial", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    assert "success 0/1, completed 0/1" in capsys.readouterr().out
    _, [row] = campaigns.read_campaign(out)
    assert (row["status"], row["success"]) == ("timeout", False)
    assert re.fullmatch(r"timed out after 0\.5 s \(simulation, at t = \d+\.\d{4} s of 300 s simulated\)",
                        row["reason"])
    assert math.isnan(row["rms_error"]) and row["length_l11"] > 0
    assert "| pd-gravity | 1 | 0 (0 %) | 0 | 0 | 0 | 0 | 0 | 1 | 0 |" in (out / "report.md").read_text()


def test_timed_out_runs_are_recorded_the_campaign_goes_on_and_a_longer_timeout_redoes_them(tmp_path, serial_rows):
    with cf.ThreadPoolExecutor(max_workers=2) as executor:
        first = _campaign(out_dir=tmp_path, executor=executor, run_timeout=1e-6, report=False)
    assert [row["status"] for row in first.rows] == ["timeout"] * 4
    assert {row["reason"] for row in first.rows} == {"timed out after 1e-06 s (loading the robot)"}
    assert _campaign(out_dir=tmp_path, run_timeout=1e-6, report=False).skipped == 4
    lines = []
    longer = _campaign(out_dir=tmp_path, run_timeout=60, log=lines.append, report=False)
    assert (longer.executed, longer.skipped) == (4, 0)
    assert "redoing     4 runs that timed out with a shorter run timeout than now (60 s)" in lines
    _same_bits(longer.rows, serial_rows)
    assert len((tmp_path / "runs.csv").read_text().splitlines()) == 5  # each run once


@pytest.mark.parametrize("value", [0, -1.0, math.inf, math.nan, "10", True])
def test_run_timeout_must_be_a_positive_number(value):
    message = f"run_timeout {value!r}: must be a positive number of seconds (leave it out for no limit)"
    with pytest.raises(CampaignSpecError, match=f"^{re.escape(message)}$"):
        _campaign(runs=1, run_timeout=value)


@pytest.mark.parametrize(("value", "shown"), [("0", "0.0"), ("-5", "-5.0"), ("soon", "'soon'")])
def test_command_refuses_a_bad_run_timeout_in_one_line(tmp_path, capsys, value, shown):
    argv = ["campaign", "five_bar", "--runs", "1", "--run-timeout", value, "--out", str(tmp_path / "out"), "--quiet"]
    assert main(argv) == 2
    assert capsys.readouterr().err == (f"error: run_timeout {shown}: must be a positive number of seconds (leave it "
                                       "out for no limit)\n")


# -- robot identity -------------------------------------------------------------------
@pytest.fixture
def robot_copy(tmp_path):
    """A copy of the five-bar's files, to edit."""
    source = Path(pa.load_robot("five_bar").description.path).parent
    folder = tmp_path / "robot"
    folder.mkdir()
    for name in ("five_bar.yaml", "five_bar.urdf"):
        shutil.copyfile(source / name, folder / name)
    return folder / "five_bar.yaml"


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1
    path.write_text(text.replace(old, new))


def _robot_campaign(sidecar, out, **options):
    settings = dict(duration=DURATION, executor="serial", progress=False, report=False, out_dir=out)
    settings.update(options)
    return run_campaign(str(sidecar), 1, "backstepping", **settings)


def test_campaign_json_records_the_resolved_robot(tmp_path):
    _campaign(runs=1, out_dir=tmp_path, report=False)
    stored = json.loads((tmp_path / "campaign.json").read_text())
    assert stored["format"] == 2
    assert stored["robot"] == campaigns.robot_identity("five_bar")
    assert set(stored["robot"]["files"]) == {"five_bar.yaml", "five_bar.urdf"}
    assert stored["robot"]["parameters"]["nominal"]["masses"]["AB"] == 0.2
    assert stored["robot"]["parameters"]["urdf"]["lengths"]["l0"] == 0.105
    assert stored["robot"]["package_version"] == pa.__version__


def test_resuming_on_a_changed_robot_is_refused_showing_what_changed(tmp_path, robot_copy):
    out = tmp_path / "out"
    _robot_campaign(robot_copy, out)
    stored = (out / "campaign.json").read_text(), (out / "runs.csv").read_text()
    _edit(robot_copy, "masses: {AB: 0.2, BC: 0.2,", "masses: {AB: 0.25, BC: 0.2,")
    message = (f"{out} holds a campaign run on a different robot (since then: five_bar.yaml changed; set nominal: "
               "mass AB 0.2 -> 0.25); choose another output folder, or resume with the robot files and the package "
               "version it was run with")
    with pytest.raises(CampaignFolderError, match=f"^{re.escape(message)}$") as caught:
        _robot_campaign(robot_copy, out)
    assert caught.value.differences["set nominal: mass AB"] == (0.25, 0.2)
    assert ((out / "campaign.json").read_text(), (out / "runs.csv").read_text()) == stored
    _edit(robot_copy, "masses: {AB: 0.25, BC: 0.2,", "masses: {AB: 0.2, BC: 0.2,")
    assert _robot_campaign(robot_copy, out).skipped == 1  # the same robot again


def test_a_changed_urdf_or_package_version_is_refused(tmp_path, robot_copy, monkeypatch):
    out = tmp_path / "out"
    _robot_campaign(robot_copy, out)
    version = pa.__version__
    monkeypatch.setattr(pa, "__version__", "99.0")  # as after an upgrade
    with pytest.raises(CampaignFolderError, match=re.escape(f"(since then: package version {version} -> 99.0); "
                                                            "choose another")):
        _robot_campaign(robot_copy, out)
    monkeypatch.undo()
    _edit(robot_copy.with_suffix(".urdf"), '<mass value="0.19"/>', '<mass value="0.3"/>')
    with pytest.raises(CampaignFolderError, match=re.escape("(since then: five_bar.urdf changed")) as caught:
        _robot_campaign(robot_copy, out)
    assert "file five_bar.urdf" in caught.value.differences


def test_a_folder_without_the_robot_identity_is_refused(tmp_path):
    _campaign(runs=1, controllers="backstepping", out_dir=tmp_path, report=False)
    path = tmp_path / "campaign.json"
    stored = json.loads(path.read_text())
    del stored["robot"]
    path.write_text(json.dumps(dict(stored, format=1)))
    message = (f"{path} does not record the identity of its robot (it was written by an earlier version), so "
               "resuming it could mix two robots; choose another output folder")
    with pytest.raises(CampaignFolderError, match=f"^{re.escape(message)}$"):
        _campaign(runs=1, controllers="backstepping", out_dir=tmp_path, report=False)


class _EditingExecutor(cf.ThreadPoolExecutor):
    """Changes the robot's sidecar before the first run starts, as an edit during a campaign would."""

    def __init__(self, sidecar):
        super().__init__(max_workers=1)
        self.sidecar = sidecar

    def submit(self, fn, *args, **kwargs):
        if args[1] == 0:
            _edit(self.sidecar, "masses: {AB: 0.2, BC: 0.2,", "masses: {AB: 0.25, BC: 0.2,")
        return super().submit(fn, *args, **kwargs)


def test_runs_on_a_robot_changed_during_the_campaign_are_not_done(tmp_path, robot_copy):
    out = tmp_path / "out"
    with _EditingExecutor(robot_copy) as executor, pytest.raises(campaigns.RobotChangedError) as caught:
        run_campaign(str(robot_copy), 2, "backstepping", duration=DURATION, executor=executor, progress=False,
                     out_dir=out, report=False)
    assert str(caught.value) == (
        f"2 run(s) were not done because the robot changed during the campaign (the robot '{robot_copy}' loaded "
        "for run 0 (backstepping) is not the campaign's (five_bar.yaml changed; set nominal: mass AB 0.2 -> 0.25); "
        f"it was not done); the 0 finished ones are kept in {out / 'runs.csv'}: restore the robot, then run the "
        "same campaign again to do the rest")
    assert caught.value.differences["set nominal: mass AB"] == (0.25, 0.2)
    assert len((out / "runs.csv").read_text().splitlines()) == 1  # nothing recorded
    _edit(robot_copy, "masses: {AB: 0.25, BC: 0.2,", "masses: {AB: 0.2, BC: 0.2,")
    result = run_campaign(str(robot_copy), 2, "backstepping", duration=DURATION, executor="serial",
                          progress=False, out_dir=out, report=False)
    assert (result.executed, result.skipped) == (2, 0)
