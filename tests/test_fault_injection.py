"""Fault injection: writers killed (SIGKILL) at random points, then checked.

A helper process imports the package once and forks one child per operation: a
streamed run and a result saved (``SimulationResult.save``, ``stream_to``), a
campaign report (``report.md`` and its figures), a campaign on a local pool of two
workers. Each child leads a process group of its own; the helper kills it after a
delay drawn (seeded) between 0 and the duration of the same operation measured
uninterrupted on this machine, so the kill points spread over the operation on a
fast or a loaded machine alike. After each kill:

- every target file is the old complete version or the new complete one (compared
  byte for byte, or loaded and compared array for array where the archive holds a
  timestamp), or absent where there was none;
- no process of the killed child's group is left (pool workers included);
- the next run into the folder leaves no temporary file, and gives the new versions.

A kill that lands before the child writes leaves the old versions: that is a pass.
No assertion is about time; nothing here uses the network.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import parallel_adaptive as pa
from parallel_adaptive.experiments.campaigns.store import RUNS_FILE, SPEC_FILE, parse_row

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs fork, /proc and SIGKILL")

ROOT = Path(__file__).resolve().parents[1]
#: Kill points per operation.
KILLS = {"result": 7, "report": 5, "campaign": 5}
#: Seconds a killed child's group may take to be gone (the workers are killed by the system).
GROUP_EXIT = 30.0
#: Seconds any operation may take before the helper gives up on it (never reached: a bound, not a measure).
OPERATION_LIMIT = 300.0

# The helper: reads one JSON request per line, forks a child that runs the operation
# in a new session, kills it after ``kill_after`` seconds (if still running), reaps it
# and answers one JSON line: pid, whether SIGKILL ended it, exit code, seconds, and the
# lines the child logged. Only the parent of a child may kill it without a pid race.
_HELPER = r'''
import json, os, select, signal, sys, time, traceback
import matplotlib
matplotlib.use("Agg")
import numpy as np
import parallel_adaptive as pa
from dataclasses import replace
from parallel_adaptive.experiments.campaigns import run_campaign
from parallel_adaptive.experiments.campaigns.report import write_report

ROBOT = pa.load_robot("five_bar")
REFERENCE = pa.SetPoint([0.1, 0.28])
CAMPAIGN = dict(duration=0.05, perturb="lengths=0.05,masses=0.1", seed=3, progress=False)
REPORT = run_campaign("five_bar", 4, "pd-gravity", executor="serial", report=False, **CAMPAIGN)
BIG = pa.simulate(ROBOT, pa.PDGravity(ROBOT), reference=REFERENCE, duration=2.0, record_energy=True, progress=False)


def result(folder, log, version):
    run = pa.simulate(ROBOT, pa.PDGravity(ROBOT), reference=REFERENCE, duration=0.5, record_energy=True,
                      progress=False, stream_to=os.path.join(folder, "run.npz"))
    log(f"streamed {len(run)} samples, {run.status}")
    BIG.save(os.path.join(folder, "copy.npz"))


def report(folder, log, version):
    runs = 2 if version == "old" else 4
    write_report(replace(REPORT.spec, runs=runs), [row for row in REPORT.rows if row["run"] < runs], folder)


def campaign(folder, log, version):
    run_campaign("five_bar", 4, "pd-gravity", executor="local", workers=2, out_dir=folder, log=log, **CAMPAIGN)


OPERATIONS = {"result": result, "report": report, "campaign": campaign}


def serve(request):
    readable, writable = os.pipe()
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.close(readable)
            os.setsid()
            os.dup2(2, 1)  # the answers' pipe is the helper's alone
            log = lambda line: os.write(writable, (line + "\n").encode())
            OPERATIONS[request["operation"]](request["folder"], log, request.get("version", "new"))
            code = 0
        except BaseException:
            traceback.print_exc()
        finally:
            os._exit(code)
    os.close(writable)
    kill_after = request.get("kill_after")
    deadline = start + (kill_after if kill_after is not None else request["limit"])
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() >= deadline:
            os.kill(pid, signal.SIGKILL)  # our unreaped child: its pid cannot have been reused
            _, status = os.waitpid(pid, 0)
            break
        time.sleep(0.002)
    seconds = time.monotonic() - start
    logged = b""
    while select.select([readable], [], [], 0)[0]:
        chunk = os.read(readable, 65536)
        if not chunk:
            break
        logged += chunk
    os.close(readable)
    killed = os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else None
    return {"pid": pid, "killed": killed, "code": code, "seconds": seconds, "log": logged.decode().splitlines()}


def main():
    print(json.dumps({"ready": os.getpid()}), flush=True)
    for line in sys.stdin:
        print(json.dumps(serve(json.loads(line))), flush=True)


main()
'''


class Helper:
    """The helper process: ``run(operation, folder, kill_after)`` forks a child for one operation."""

    def __init__(self, folder: Path):
        self.errors = folder / "helper-stderr.txt"
        self._stderr = open(self.errors, "w")
        environment = dict(os.environ, PYTHONPATH=str(ROOT))  # the package under test, not an installed copy
        self.process = subprocess.Popen([sys.executable, "-c", _HELPER], cwd=ROOT, env=environment, text=True,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                        start_new_session=True)
        self._answer()

    def _answer(self) -> dict:
        line = self.process.stdout.readline()
        if not line:
            pytest.fail(f"the helper process ended: {self.errors.read_text()[-4000:]}")
        return json.loads(line)

    def run(self, operation: str, folder: Path, kill_after: float | None = None, version: str = "new") -> dict:
        """Fork a child that runs ``operation`` into ``folder``, SIGKILLed after ``kill_after`` seconds.

        Returns:
            ``{"pid", "killed", "code", "seconds", "log"}``, once the child is reaped and
            every process of its group has gone.
        """
        request = dict(operation=operation, folder=str(folder), kill_after=kill_after, version=version,
                       limit=OPERATION_LIMIT)
        self.process.stdin.write(json.dumps(request) + "\n")
        self.process.stdin.flush()
        answer = self._answer()
        if kill_after is None:
            assert not answer["killed"] and answer["code"] == 0, self.errors.read_text()[-4000:]
        assert_group_gone(answer["pid"])
        return answer

    def close(self) -> None:
        self.process.stdin.close()
        try:
            self.process.wait(timeout=60)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
            self.process.stdout.close()
            self._stderr.close()
        assert_group_gone(self.process.pid)


@pytest.fixture(scope="module")
def helper(tmp_path_factory):
    process = Helper(tmp_path_factory.mktemp("helper"))
    yield process
    process.close()


def _group(pgid: int) -> list[int]:
    """The processes of the process group ``pgid`` that have not exited (zombies are left out)."""
    members = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            text = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        state, _, group = text[text.rindex(")") + 2:].split()[:3]
        if int(group) == pgid and state != "Z":
            members.append(int(entry))
    return members


def _command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")[:200]
    except OSError:
        return "(gone)"


def assert_group_gone(pgid: int) -> None:
    """No process of the group ``pgid`` is left, within GROUP_EXIT seconds; those left are killed."""
    deadline = time.monotonic() + GROUP_EXIT
    while _group(pgid) and time.monotonic() < deadline:
        time.sleep(0.02)
    left = _group(pgid)
    if left:
        commands = {pid: _command_line(pid) for pid in left}
        os.killpg(pgid, signal.SIGKILL)
        pytest.fail(f"processes of the killed child's group {pgid} are still running: {commands}")


_TEMPORARY = r"^\..+\.pa(\d+)-[0-9a-f]{8}-[0-9a-f]+\.part$"


def temporaries(folder: Path) -> list[str]:
    """Temporary files of the atomic writes (``.<name>.pa<pid>-<host>-<token>.part``) and the
    folders of streamed runs (``<name>.npz.parts``) in ``folder``."""
    if not folder.exists():
        return []
    return sorted(p.name for p in folder.iterdir() if re.match(_TEMPORARY, p.name) or p.name.endswith(".parts"))


def kill_points(seed: int, count: int, duration: float) -> list[float]:
    """``count`` kill delays between 0 and ``duration`` seconds: one drawn uniformly in each of
    ``count`` equal parts of the operation (so that they spread over it), in a random order."""
    rng = np.random.default_rng(seed)
    points = (np.arange(count) + rng.uniform(0.0, 1.0, count)) * duration / count
    return [float(point) for point in rng.permutation(points)]


# -- (a) SimulationResult.save and stream_to --------------------------------------------------
RESULT_FILES = ("run.npz", "copy.npz")


def _same(a: pa.SimulationResult, b: pa.SimulationResult) -> bool:
    arrays = ("t", "q", "v", "x", "x_dot", "x_desired", "tau", "energy", "estimates")
    if (a.status, a.message, len(a)) != (b.status, b.message, len(b)) or a.signals.keys() != b.signals.keys():
        return False
    for name in arrays:
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None) or (x is not None and not np.array_equal(x, y)):
            return False
    return all(np.array_equal(a.signals[k], b.signals[k]) for k in a.signals)


def result_version(path: Path, versions: dict) -> str:
    """Which of ``versions`` ({name: SimulationResult}) the file holds; it must load whole."""
    loaded = pa.load_result(path)  # raises ResultFileError on a partial or damaged file
    matches = [name for name, result in versions.items() if _same(loaded, result)]
    assert matches, f"{path} loads, but holds neither the old nor the new result"
    return matches[0]


def test_killed_saves_and_streamed_runs_leave_the_old_or_the_new_result(helper, tmp_path):
    robot = pa.load_robot("five_bar")
    old = tmp_path / "old"
    for name, duration in zip(RESULT_FILES, (0.02, 0.01), strict=True):
        pa.simulate(robot, lambda t, q, v: np.zeros(2), duration=duration, progress=False).save(old / name)
    reference = tmp_path / "reference"
    duration = helper.run("result", reference)["seconds"]
    versions = {name: {"old": pa.load_result(old / name), "new": pa.load_result(reference / name)}
                for name in RESULT_FILES}
    folder = tmp_path / "folder"
    seen = []
    for delay in kill_points(11, KILLS["result"], duration):
        shutil.rmtree(folder, ignore_errors=True)
        shutil.copytree(old, folder)
        answer = helper.run("result", folder, kill_after=delay)
        found = {name: result_version(folder / name, versions[name]) for name in RESULT_FILES}
        seen.append((round(delay, 3), answer["killed"], found, temporaries(folder)))
        helper.run("result", folder)  # the next run into the folder
        assert temporaries(folder) == [], seen
        assert {name: result_version(folder / name, versions[name]) for name in RESULT_FILES} == \
            {name: "new" for name in RESULT_FILES}


# -- (b) a campaign's report ------------------------------------------------------------------
def _contents(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in sorted(folder.iterdir()) if path.is_file()}


def test_a_killed_report_leaves_each_file_old_or_new(helper, tmp_path):
    helper.run("report", tmp_path / "old", version="old")
    duration = helper.run("report", tmp_path / "new")["seconds"]
    old, new = _contents(tmp_path / "old"), _contents(tmp_path / "new")
    assert sorted(new) == sorted(old) and "report.md" in new and len(new) >= 6
    folder = tmp_path / "folder"
    seen = []
    for delay in kill_points(12, KILLS["report"], duration):
        shutil.rmtree(folder, ignore_errors=True)
        shutil.copytree(tmp_path / "old", folder)
        answer = helper.run("report", folder, kill_after=delay)
        found = {}
        for name in new:
            content = (folder / name).read_bytes()
            assert content in (old[name], new[name]), f"{name} is neither the old nor the new file after {seen}"
            found[name] = "old" if content == old[name] else "new"
        seen.append((round(delay, 3), answer["killed"], found, temporaries(folder)))
        helper.run("report", folder)  # the next run into the folder
        assert temporaries(folder) == [], seen
        assert _contents(folder) == new


# -- (c) a campaign on a local pool ------------------------------------------------------------
def _rows(folder: Path) -> dict:
    """The complete rows of runs.csv by (run, controller), without the wall time; a torn last line is left out."""
    text = (folder / RUNS_FILE).read_text()
    header, *lines = text.split("\n")
    rows = {}
    for line in lines[:-1]:  # the last is "" or a line torn by the kill
        cells = next(csv.reader([line]))
        row = parse_row(dict(zip(header.split(","), cells, strict=True)))
        row.pop("wall_time")
        key = (row["run"], row["controller"])
        assert key not in rows, f"run {key} is twice in {folder / RUNS_FILE}"
        rows[key] = row
    return rows


def _same_rows(found: dict, reference: dict) -> None:
    for key, row in found.items():
        expected = reference[key]
        assert row.keys() == expected.keys()
        for name, value in row.items():
            if isinstance(value, float):
                assert np.float64(value).tobytes() == np.float64(expected[name]).tobytes(), (key, name)
            else:
                assert value == expected[name], (key, name)


def _interrupted_state(reference: Path, folder: Path, rows: int | None) -> None:
    """``folder`` as a campaign interrupted after ``rows`` runs (None: never started); the
    temporary files that runs killed before left in it are kept."""
    for path in folder.iterdir() if folder.exists() else ():
        if not re.match(_TEMPORARY, path.name):
            path.unlink()
    if rows is not None:
        folder.mkdir(exist_ok=True)
        shutil.copy(reference / SPEC_FILE, folder / SPEC_FILE)
        lines = (reference / RUNS_FILE).read_text().split("\n")
        (folder / RUNS_FILE).write_text("\n".join(lines[:1 + rows]) + "\n")


def test_a_killed_campaign_keeps_whole_files_leaves_no_process_and_resumes_to_the_same_bits(helper, tmp_path):
    reference = tmp_path / "reference"
    duration = helper.run("campaign", reference)["seconds"]
    files = _contents(reference)
    rows = _rows(reference)
    assert len(rows) == 4 and (reference / RUNS_FILE).read_text().endswith("\n")
    header = (reference / RUNS_FILE).read_text().split("\n")[0]
    folder = tmp_path / "folder"
    rng = np.random.default_rng(14)
    seen = []
    for k, delay in enumerate(kill_points(13, KILLS["campaign"], duration)):
        done = None if k == 0 else int(rng.integers(0, len(rows) + 1))
        _interrupted_state(reference, folder, done)
        answer = helper.run("campaign", folder, kill_after=delay)
        left = temporaries(folder)
        recorded = len(_rows(folder)) if (folder / RUNS_FILE).exists() else None
        seen.append((round(delay, 3), done, answer["killed"], recorded, left))
        for name, content in files.items():
            path = folder / name
            if name == RUNS_FILE:
                if path.exists():
                    assert path.read_text().split("\n")[0] == header
                    _same_rows(_rows(folder), rows)
            elif path.exists():
                assert path.read_bytes() == content, f"{name} is not the complete file after {seen}"
        if answer["log"]:  # the child opened the folder: it removed what the runs killed before it left
            assert all(int(re.match(_TEMPORARY, name).group(1)) == answer["pid"]
                       for name in left if not name.endswith(".parts")), seen
    helper.run("campaign", folder)  # the next run: resumes and finishes
    assert temporaries(folder) == [], seen
    final = _rows(folder)
    assert sorted(final) == sorted(rows), seen
    _same_rows(final, rows)
    assert {name: content for name, content in _contents(folder).items() if name != RUNS_FILE} == \
        {name: content for name, content in files.items() if name != RUNS_FILE}
