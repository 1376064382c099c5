"""Files: malformed result files, outputs checked before the work, atomic writes.

Every malformed result file raises one ResultFileError that names it; every output
that cannot be written is refused before any simulation; a write that still fails
late keeps what was computed in a fallback folder; a write killed midway leaves the
old file whole and a temporary file that the next write into the folder removes.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import shipped_robot

import parallel_adaptive as pa
from parallel_adaptive import files
from parallel_adaptive import reproduce as reproduce_module
from parallel_adaptive.files import OutputError
from parallel_adaptive.results import ResultFileError

DT = 1e-3
ROOT = Path(__file__).resolve().parents[1]


def zero_torque(t, q, v):
    return np.zeros(2)


@pytest.fixture(scope="module")
def five_bar():
    return shipped_robot("five_bar")


@pytest.fixture(scope="module")
def saved(five_bar, tmp_path_factory):
    """A short run saved to a file: (path, its bytes, its header, its arrays)."""
    result = pa.simulate(five_bar, zero_torque, reference=pa.SetPoint([0.1, 0.28]), duration=0.02, dt=DT,
                         record_energy=True, progress=False)
    result.signals["e"] = np.zeros((len(result), 2))
    path = result.save(tmp_path_factory.mktemp("saved") / "run.npz")
    with np.load(path) as content:
        arrays = {name: content[name] for name in content.files if name != "header"}
        header = json.loads(str(content["header"]))
    return path, path.read_bytes(), header, arrays


@pytest.fixture
def temporary_dir(tmp_path, monkeypatch):
    """The temporary directory of the fallback folders, inside tmp_path."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _written(tmp_path, header, arrays, name="bad.npz") -> Path:
    path = tmp_path / name
    np.savez(path, header=np.array(json.dumps(header)), **arrays)
    return path


def _load_error(path) -> str:
    with pytest.raises(ResultFileError) as caught:
        pa.load_result(path)
    assert caught.value.path == str(path)
    return str(caught.value)


KEYS = "format, message, meta, status"


# -- outputs checked before the work ----------------------------------------------------------
def _bad_outputs(tmp_path) -> dict:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.npz").mkdir()
    return {"file as parent": (tmp_path / "afile" / "run.npz", f"{tmp_path / 'afile'} is not a folder"),
            "folder as target": (tmp_path / "adir.npz", "is a folder; give the path of a file to write"),
            "/dev/null/x": (Path("/dev/null/x.npz"), "/dev/null is not a folder")}


@pytest.mark.skipif(os.name == "nt" or os.geteuid() == 0, reason="file permissions do not bind this user")
def test_an_output_folder_without_permission(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    with pytest.raises(OutputError, match=re.escape(f"--out {locked / 'run.npz'}: cannot write in {locked} "
                                                    "(Permission denied)")):
        files.check_output_file(locked / "run.npz", "--out")
    with pytest.raises(OutputError, match=re.escape(f"--out {locked / 'new' / 'deeper'}: cannot write in {locked}")):
        files.check_output_folder(locked / "new" / "deeper", "--out")


def test_checks_make_nothing_and_accept_missing_folders(tmp_path):
    assert files.check_output_file(tmp_path / "a" / "b" / "run.npz") == tmp_path / "a" / "b" / "run.npz"
    assert files.check_output_folder(tmp_path / "c" / "d") == tmp_path / "c" / "d"
    (tmp_path / "old.npz").write_text("old")
    files.check_output_file(tmp_path / "old.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.npz"]


def test_outputs_go_to_the_fallback_from_the_first_failure_on(tmp_path, temporary_dir):
    outputs = files.Outputs(tmp_path / "out")
    assert outputs.write(lambda folder: files.write_text(folder / "a.txt", "a")) == tmp_path / "out" / "a.txt"
    (tmp_path / "out" / "b.txt").mkdir()  # a folder where a file is to go
    second = outputs.write(lambda folder: files.write_text(folder / "b.txt", "b"))
    third = outputs.write(lambda folder: files.write_text(folder / "c.txt", "c"))
    assert second.parent == third.parent == outputs.fallback and outputs.fallback.parent == temporary_dir
    assert second.read_text() == "b" and third.read_text() == "c"
    with pytest.raises(OutputError) as caught:
        outputs.finish()
    assert str(caught.value).startswith(f"cannot write {tmp_path / 'out' / 'b.txt'}: ")
    assert str(caught.value).endswith(f"; it and the outputs after it were written to {outputs.fallback}{os.sep} "
                                      "instead")
    assert caught.value.fallback == str(outputs.fallback)


# -- atomic writes -----------------------------------------------------------------------
def _parts(folder: Path) -> list[str]:
    return sorted(name for name in os.listdir(folder) if name.endswith(".part"))


def test_a_failed_write_keeps_the_old_file_whole(tmp_path):
    from matplotlib.figure import Figure

    path = files.write_text(tmp_path / "report.md", "old\n")
    with pytest.raises(RuntimeError, match="midway"), files.atomic_file(path, text=True) as stream:
        stream.write("new, half")
        raise RuntimeError("midway")
    assert path.read_text() == "old\n"
    figure = Figure()
    figure.add_subplot().plot([0, 1])
    png = files.save_figure(figure, tmp_path / "figure.png")
    before = png.read_bytes()
    with pytest.raises(ValueError, match="not supported"):
        files.save_figure(figure, tmp_path / "figure.nope")
    assert png.read_bytes() == before and _parts(tmp_path) == []


def test_every_writer_renames_a_temporary_file_into_place(saved, tmp_path, monkeypatch, five_bar):
    from parallel_adaptive.plotting import plot_result

    renames = []
    real_replace = os.replace

    def spy(source, destination):
        renames.append((Path(source), Path(destination)))
        real_replace(source, destination)

    monkeypatch.setattr(files.os, "replace", spy)
    result = pa.load_result(saved[0])
    written = [result.save(tmp_path / "run.npz"), plot_result(result, tmp_path / "run.png")]
    written += reproduce_module.write_metrics_table([("setpoint", "pd", result.metrics(five_bar))], tmp_path)
    assert [destination for _, destination in renames] == written
    for source, destination in renames:
        assert source.parent == destination.parent and re.fullmatch(
            rf"\.{re.escape(destination.name)}\.pa{os.getpid()}-[0-9a-f]{{8}}-[0-9a-f]+\.part", source.name)
    assert _parts(tmp_path) == []


def test_the_campaign_report_is_written_atomically(tmp_path, monkeypatch):
    destinations = []
    real_replace = os.replace
    monkeypatch.setattr(files.os, "replace", lambda a, b: (destinations.append(Path(b).name), real_replace(a, b)))
    result = pa.run_campaign("five_bar", 1, "backstepping", duration=0.02, executor="serial", progress=False,
                             out_dir=tmp_path)
    assert {"campaign.json", "runs.csv", "report.md", "success_rate.png", "rms_error.png"} <= set(destinations)
    assert result.report.read_text().startswith("# Campaign: five_bar") and _parts(tmp_path) == []


_KILLED_WRITE = """
import os, sys
from parallel_adaptive import files
with files.atomic_file(sys.argv[1], text=True) as stream:
    stream.write("new, half")
    stream.flush()
    os._exit(9)
"""


@pytest.mark.skipif(os.name == "nt", reason="temporary files are only cleaned where processes can be probed")
def test_a_killed_write_leaves_the_old_file_and_a_part_that_the_next_write_removes(tmp_path, saved):
    path = files.write_text(tmp_path / "metrics.md", "old\n")
    killed = subprocess.run([sys.executable, "-c", _KILLED_WRITE, str(path)], cwd=ROOT, timeout=60)
    assert killed.returncode == 9
    assert path.read_text() == "old\n"
    (left,) = _parts(tmp_path)
    assert left.startswith(".metrics.md.pa")
    other_host = tmp_path / ".run.npz.pa1-00000000-ab.part"
    alive = tmp_path / f".run.npz.pa{os.getppid()}-{files._HOST}-ab.part"
    other_host.write_text("")
    alive.write_text("")
    pa.load_result(saved[0]).save(tmp_path / "run.npz")
    assert _parts(tmp_path) == sorted([other_host.name, alive.name])
