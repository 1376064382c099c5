"""One line on stderr for every bad input of the command line, exit status 2, no traceback.

Malformed command lines (argparse's errors), the viewer's warning about URDF
visuals that cannot be loaded (the C++ parser's own output captured), a row of a
campaign's runs.csv that cannot be written (a file-size limit stands for a full
disk) and a runs.csv that cannot be read: each is run as
``python -m parallel_adaptive ...`` and its stderr compared whole.
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import signal
import socket
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import parallel_adaptive as pa
from parallel_adaptive.experiments.campaigns import run_campaign
from parallel_adaptive.viewer import scene

ROOT = Path(__file__).resolve().parents[1]
#: The package under test, not an installed copy.
ENVIRONMENT = dict(os.environ, PYTHONPATH=str(ROOT))
PROGRAM = "python -m parallel_adaptive"


def command(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "parallel_adaptive", *arguments]


# -- argparse's errors ------------------------------------------------------------------
CASES = {
    "a malformed integer": (
        ["campaign", "five_bar", "--runs", "abc", "--out", "{out}"],
        f"error: argument --runs: invalid int value: 'abc' (see {PROGRAM} campaign --help)"),
    "a malformed number": (
        ["simulate", "five_bar", "--duration", "x", "--out", "{out}"],
        f"error: argument --duration: invalid float value: 'x' (see {PROGRAM} simulate --help)"),
    "a fraction for an integer": (
        ["campaign", "five_bar", "--runs", "2", "--seed", "1.5", "--out", "{out}"],
        f"error: argument --seed: invalid int value: '1.5' (see {PROGRAM} campaign --help)"),
    "an unknown option": (
        ["info", "five_bar", "--verbose"],
        f"error: unrecognized arguments: --verbose (see {PROGRAM} info --help)"),
    "a missing option": (
        ["simulate", "five_bar"],
        f"error: the following arguments are required: --out (see {PROGRAM} simulate --help)"),
    "an option without its value": (
        ["view", "five_bar", "--port"],
        f"error: argument --port: expected one argument (see {PROGRAM} view --help)"),
    "an unknown choice": (
        ["simulate", "five_bar", "--controller", "lqr", "--out", "{out}"],
        "error: argument --controller: invalid choice: 'lqr' (choose from 'backstepping', 'adaptive-jacobian', "
        f"'computed-torque', 'pd-gravity') (see {PROGRAM} simulate --help)"),
    "an unknown command": (
        ["simulat", "five_bar"],
        "error: argument command: invalid choice: 'simulat' (choose from 'info', 'simulate', 'reproduce', "
        f"'campaign', 'view') (see {PROGRAM} --help)"),
    "no command": (
        [],
        f"error: the following arguments are required: command (see {PROGRAM} --help)"),
}


@pytest.fixture(scope="module")
def argparse_runs(tmp_path_factory):
    """Every case of CASES run at once (each is a new interpreter): {case: (out folder, CompletedProcess)}."""
    started = {}
    for case, (arguments, _) in CASES.items():
        out = tmp_path_factory.mktemp("out") / "result"
        process = subprocess.Popen(command(*(a.format(out=out) for a in arguments)), cwd=ROOT, env=ENVIRONMENT,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        started[case] = (out, process)
    runs = {}
    for case, (out, process) in started.items():
        stdout, stderr = process.communicate(timeout=120)
        runs[case] = (out, subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr))
    return runs


@pytest.mark.parametrize("case", list(CASES))
def test_a_malformed_command_line_is_one_line_and_exit_2(argparse_runs, case):
    out, run = argparse_runs[case]
    assert run.returncode == 2
    assert run.stderr == CASES[case][1] + "\n"
    assert run.stdout == ""
    assert not out.exists()


# -- the viewer: URDF visuals that cannot be loaded ----------------------------------------
def robot_with_mesh(root: Path, content: str) -> tuple[Path, Path]:
    """A copy of the five-bar whose base link is drawn by ``meshes/base.stl`` holding ``content``."""
    robot = root / "five_bar"
    shutil.copytree(ROOT / "robots" / "five_bar", robot)
    urdf = robot / "five_bar.urdf"
    urdf.write_text(urdf.read_text().replace('<sphere radius="0.008"/>', '<mesh filename="meshes/base.stl"/>', 1))
    mesh = robot / "meshes" / "base.stl"
    mesh.parent.mkdir()
    mesh.write_text(content)
    return robot / "five_bar.yaml", mesh.resolve()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_view_of_an_unreadable_mesh_warns_in_one_line_and_serves(tmp_path):
    sidecar, mesh = robot_with_mesh(tmp_path, "not a mesh\n")
    port = free_port()
    view = subprocess.Popen(command("view", str(sidecar), "--port", str(port)), cwd=ROOT, env=ENVIRONMENT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = view.stdout.readline()
        assert line.startswith(f"viewer       http://127.0.0.1:{port}/static/"), line + view.stderr.read()
        view.send_signal(signal.SIGINT)
        stdout, stderr = view.communicate(timeout=30)
    finally:
        if view.poll() is None:
            view.kill()
            view.communicate()
    assert view.returncode == 0
    assert re.fullmatch(
        f"warning: the URDF visuals of 'five_bar' cannot be loaded \\(Could not load resource {re.escape(str(mesh))}; "
        r"[^\n;]+\); drawing its joints and rods only\n", stderr), stderr


def test_the_parser_output_of_the_visuals_is_captured_into_the_warning(tmp_path, capfd):
    """The model was built from the URDF before it was edited: only the visuals meet the
    malformed scale, which Pinocchio's URDF parser reports on the process's stderr."""
    sidecar, _ = robot_with_mesh(tmp_path, "solid t\nendsolid t\n")
    robot = pa.load_robot(sidecar)
    urdf = sidecar.parent / "five_bar.urdf"
    urdf.write_text(urdf.read_text().replace('filename="meshes/base.stl"', 'filename="meshes/base.stl" scale="1 1"'))
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parts = scene.robot_parts(robot)
    assert capfd.readouterr() == ("", "")
    assert [str(warning.message) for warning in caught] == [
        "the URDF visuals of 'five_bar' cannot be loaded (Pinocchio's URDF parser: Mesh scale was specified, but "
        "could not be parsed: Parser found 2 elements but 3 expected while parsing vector [1 1]; Could not parse "
        "visual element for Link [base]); drawing its joints and rods only"
    ]
    assert parts and not [part for part in parts if part.shape == "mesh"]


# -- a campaign's runs.csv that cannot grow ----------------------------------------------------
CAMPAIGN = dict(duration=0.05, seed=5, executor="serial", progress=False)


@pytest.mark.skipif(not hasattr(resource, "RLIMIT_FSIZE"), reason="needs a file-size limit")
def test_a_row_that_cannot_be_appended_is_one_line_and_the_finished_rows_are_kept(tmp_path):
    out = tmp_path / "campaign"
    done = run_campaign("five_bar", 3, "pd-gravity", out_dir=out, report=False, **CAMPAIGN)
    runs = out / "runs.csv"
    before = runs.read_text()
    # every file may be as large as those rewritten on opening the folder, not one row more
    limit = max(runs.stat().st_size, (out / "campaign.json").stat().st_size) + 10

    def limit_file_size():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    arguments = ["campaign", "five_bar", "--runs", "4", "--controller", "pd-gravity", "--duration", "0.05", "--seed",
                 "5", "--executor", "serial", "--out", str(out), "--quiet"]
    run = subprocess.run(command(*arguments), cwd=ROOT, env=ENVIRONMENT, capture_output=True, text=True,
                         timeout=300, preexec_fn=limit_file_size)
    assert run.returncode == 2
    assert run.stderr == (f"error: cannot append run 3 (pd-gravity) to {runs}: File too large; it keeps the 3 run(s) "
                          "finished before, and the same campaign run again does the rest\n")
    assert runs.read_text().startswith(before) and len(runs.read_text()) == limit  # a torn fourth row
    resumed = run_campaign("five_bar", 4, "pd-gravity", out_dir=out, report=False, **CAMPAIGN)
    assert (resumed.executed, resumed.skipped) == (1, 3)
    assert [row["seed"] for row in resumed.rows[:3]] == [row["seed"] for row in done.rows]
    assert len(runs.read_text().splitlines()) == 5 and runs.read_text().startswith(before)


def test_a_runs_csv_that_cannot_be_read_is_one_line(tmp_path):
    out = tmp_path / "campaign"
    run_campaign("five_bar", 1, "pd-gravity", out_dir=out, report=False, **CAMPAIGN)
    runs = out / "runs.csv"
    runs.unlink()
    runs.mkdir()
    arguments = ["campaign", "five_bar", "--runs", "1", "--controller", "pd-gravity", "--duration", "0.05", "--seed",
                 "5", "--executor", "serial", "--out", str(out), "--quiet"]
    run = subprocess.run(command(*arguments), cwd=ROOT, env=ENVIRONMENT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 2
    assert run.stderr == (f"error: cannot read {runs} (Is a directory); make it a readable file to resume the "
                          "campaign, or choose another output folder\n")
