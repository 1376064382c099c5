"""One line on stderr for every bad input of the command line, exit status 2, no traceback.

Malformed command lines (argparse's errors) are run as ``python -m parallel_adaptive
...`` and their stderr compared whole.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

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
