"""What a new user's mistakes give: a clear error of the library's family, and nothing half-written.

* A campaign refused for its executor (unknown, malformed, unreachable) writes
  nothing into --out, so the corrected command is not refused as "a different
  campaign"; an existing campaign folder is left as it was.
* A campaign's results refuse an unknown column or controller label, naming the
  valid ones, instead of a KeyError, a NaN or an empty array.
* A result file's path: an existing folder, or a suffix other than .npz, is
  refused (``save``, ``stream_to``, ``simulate --out``); no suffix adds .npz.
* ``reproduce``'s summary names the files it wrote (no runs *.npz with
  --save-runs none).
* A closed stdout (``... | head -1``) ends the command quietly, status 1.
"""

from __future__ import annotations

import json
import os
import re
import subprocess

import numpy as np
import pytest
from test_cli_errors import ENVIRONMENT, ROOT, command

import parallel_adaptive as pa
from parallel_adaptive.cli import main
from parallel_adaptive.experiments import reproduce as reproduce_module
from parallel_adaptive.experiments.campaigns import ExecutorError, run_campaign
from parallel_adaptive.files import OutputError
from parallel_adaptive.simulation.results import result_path

DT = 1e-3
CAMPAIGN = dict(duration=0.02, executor="serial", progress=False, report=False)


def cli(*arguments: str, cwd=ROOT, env=ENVIRONMENT) -> subprocess.CompletedProcess:
    return subprocess.run(command(*arguments), cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def zero_torque(t, q, v):
    return np.zeros(2)


# -- 1. a refused campaign writes nothing -------------------------------------------------------------
def test_a_campaign_refused_for_its_executor_writes_nothing_and_the_fixed_command_runs(tmp_path):
    out = tmp_path / "campE"
    refused = cli("campaign", "five_bar", "--runs", "2", "--executor", "foo", "--out", str(out), "--quiet")
    assert refused.returncode == 2
    assert refused.stderr == ("error: unknown executor 'foo'; use 'local', 'serial', 'dask://HOST:PORT', a "
                              "distributed.Client or a concurrent.futures.Executor\n")
    assert not out.exists()
    fixed = cli("campaign", "five_bar", "--runs", "2", "--duration", "0.02", "--executor", "serial", "--out",
                str(out), "--quiet")
    assert fixed.returncode == 0, fixed.stderr
    assert "2 runs executed, 0 already done" in fixed.stdout
    assert json.loads((out / "campaign.json").read_text())["spec"]["duration"] == 0.02


@pytest.mark.parametrize(("executor", "message"), [
    ("dask://nohost", "executor 'dask://nohost': expected dask://HOST:PORT"),
    ("dask://127.0.0.1:1", "Dask"),  # no scheduler there (or Dask not installed)
])
def test_a_dask_executor_that_cannot_be_used_writes_nothing(tmp_path, executor, message):
    out = tmp_path / "out"
    with pytest.raises(ExecutorError, match=re.escape(message)):
        run_campaign("five_bar", 1, "pd-gravity", out_dir=out, connect_timeout=0.5,
                     **dict(CAMPAIGN, executor=executor))
    assert not out.exists()


def test_a_refused_resumption_leaves_the_campaign_folder_as_it_was(tmp_path):
    out = tmp_path / "out"
    run_campaign("five_bar", 1, "pd-gravity", out_dir=out, **CAMPAIGN)
    before = {path.name: path.read_bytes() for path in out.iterdir()}
    with pytest.raises(ExecutorError, match="^unknown executor 'foo'"):
        run_campaign("five_bar", 2, "pd-gravity", out_dir=out, **dict(CAMPAIGN, executor="foo"))
    assert {path.name: path.read_bytes() for path in out.iterdir()} == before
    assert run_campaign("five_bar", 2, "pd-gravity", out_dir=out, **CAMPAIGN).skipped == 1


# -- 2. a campaign's results refuse unknown names ------------------------------------------------------
@pytest.fixture(scope="module")
def campaign():
    return run_campaign("five_bar", 2, ["pd-gravity", "backstepping"], **CAMPAIGN)


@pytest.mark.parametrize("call", [
    lambda result: result.success_rate("backstep"),
    lambda result: result.values("rms_error", "backstep"),
    lambda result: result.of("backstep"),
])
def test_an_unknown_controller_label_is_refused_naming_the_labels(campaign, call):
    message = 'Controller "backstep" is not in this campaign; controllers are: backstepping, pd-gravity'
    with pytest.raises(pa.NameNotFoundError, match=f"^{re.escape(message)}$") as caught:
        call(campaign)
    assert (caught.value.kind, caught.value.name) == ("controller", "backstep")


def test_an_unknown_column_is_refused_naming_the_columns(campaign):
    with pytest.raises(pa.NameNotFoundError, match=r'^Column "rms_eror" is not in this campaign\'s runs.csv; '
                                                   r"columns are: .*\brms_error\b") as caught:
        campaign.values("rms_eror", "backstepping")
    assert "final_error" in caught.value.valid and "wall_time" in caught.value.valid
    with pytest.raises(pa.InvalidInputError, match="^column 'status' holds text, not numbers"):
        campaign.values("status")


def test_known_names_still_give_the_values(campaign):
    assert campaign.values("rms_error", "backstepping").shape == (2,)
    assert campaign.values("seed").shape == (4,)
    assert 0.0 <= campaign.success_rate("pd-gravity") <= 1.0


# -- 3. a result file's path ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_result():
    return pa.simulate(pa.load_robot("five_bar"), zero_torque, duration=0.01, dt=DT, progress=False)


def test_save_refuses_a_folder_and_another_suffix_writing_nothing(short_result, tmp_path):
    folder = tmp_path / "newuser"
    folder.mkdir()
    with pytest.raises(OutputError, match=re.escape(f"path {folder}: is a folder; give the path of a file to write")):
        short_result.save(folder)
    with pytest.raises(pa.InvalidInputError, match=re.escape(
            f"path {tmp_path / 'x.txt'}: a result file ends in .npz, not .txt; give {tmp_path / 'x.npz'} "
            f"(or {tmp_path / 'x.txt'}.npz to keep the whole name)")):
        short_result.save(tmp_path / "x.txt")
    assert [path.name for path in tmp_path.iterdir()] == ["newuser"] and not list(folder.iterdir())
    assert short_result.save(tmp_path / "run") == tmp_path / "run.npz"


@pytest.mark.parametrize(("name", "error", "message"), [
    ("newuser", OutputError, "stream_to {path}: is a folder"),
    ("x.txt", pa.InvalidInputError, "stream_to {path}: a result file ends in .npz, not .txt"),
])
def test_stream_to_refuses_a_folder_and_another_suffix_before_the_run(tmp_path, name, error, message):
    path = tmp_path / name
    if name == "newuser":
        path.mkdir()
    with pytest.raises(error, match=re.escape(message.format(path=path))):
        pa.simulate(pa.load_robot("five_bar"), zero_torque, duration=0.01, dt=DT, progress=False, stream_to=path)
    assert [p.name for p in tmp_path.iterdir()] == (["newuser"] if name == "newuser" else [])


def test_simulate_out_refuses_a_folder_and_another_suffix_in_one_line(tmp_path):
    (tmp_path / "newuser").mkdir()
    folder = cli("simulate", "five_bar", "--duration", "0.01", "--out", "newuser", cwd=tmp_path)
    assert (folder.returncode, folder.stderr) == (2, "error: --out newuser: is a folder; give the path of a file "
                                                     "to write\n")
    suffix = cli("simulate", "five_bar", "--duration", "0.01", "--out", "x.txt", cwd=tmp_path)
    assert (suffix.returncode, suffix.stderr) == (2, "error: --out x.txt: a result file ends in .npz, not .txt; "
                                                     "give x.npz (or x.txt.npz to keep the whole name)\n")
    assert [p.name for p in tmp_path.iterdir()] == ["newuser"]


# -- 4. reproduce's summary names what it wrote ----------------------------------------------------------
@pytest.mark.parametrize(("argv", "written"), [
    (["--save-runs", "none"], "(figures *.png, metrics.csv, metrics.md, metrics.json, details.json)"),
    ([], "(figures *.png, metrics.csv, metrics.md, metrics.json, details.json, runs *.npz (the comparison group))"),
    (["--save-runs", "all", "--long"],
     "(figures *.png, metrics.csv, metrics.md, metrics.json, details.json, long_metrics.json, runs *.npz "
     "(every run))"),
])
def test_the_reproduce_summary_names_the_files_written(tmp_path, capsys, monkeypatch, argv, written):
    asked = {}
    monkeypatch.setattr(reproduce_module, "reproduce", lambda out, duration, **options: asked.update(options) or [])
    assert main(["reproduce", "--out", str(tmp_path / "repro"), *argv]) == 0
    assert asked["save_runs"] == (argv[1] if argv else "comparison")
    assert capsys.readouterr().out.splitlines()[-1] == f"written to   {tmp_path / 'repro'}/ {written}"


# -- 5. a closed stdout -------------------------------------------------------------------------------
@pytest.mark.parametrize("buffered", [True, False])
def test_a_closed_stdout_ends_the_command_quietly(buffered):
    environment = dict(ENVIRONMENT)
    environment.pop("PYTHONUNBUFFERED", None)
    if not buffered:
        environment["PYTHONUNBUFFERED"] = "1"
    reader, writer = os.pipe()
    os.close(reader)  # as `| head -1` does once it has its line: every write to the pipe fails
    try:
        run = subprocess.run(command("info", "five_bar"), cwd=ROOT, env=environment, stdout=writer,
                             stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(writer)
    assert (run.returncode, run.stderr) == (1, "")


def test_main_stops_quietly_when_stdout_breaks(monkeypatch, capsys):
    def broken(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr("parallel_adaptive.cli._info", broken)
    assert main(["info", "five_bar"]) == 1  # capsys's stdout has no file descriptor to point elsewhere
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(("name", "written"), [("run_dt0.001", "run_dt0.001.npz"), ("sweep_k1.5", "sweep_k1.5.npz"),
                                              ("run.NPZ", "run.npz"), ("run", "run.npz"), ("run.npz", "run.npz")])
def test_a_result_name_with_a_number_keeps_it_and_gains_npz(tmp_path, name, written):
    assert result_path(tmp_path / name, "--out") == tmp_path / written
