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
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import shipped_robot

import parallel_adaptive as pa
from parallel_adaptive import ResultFileError, files
from parallel_adaptive.cli import main
from parallel_adaptive.experiments import reproduce as reproduce_module
from parallel_adaptive.files import OutputError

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


# -- malformed result files ---------------------------------------------------------------
def test_a_saved_result_loads(saved):
    path, _, _, _ = saved
    assert pa.load_result(path).completed


@pytest.mark.parametrize("size", [0, 1, 3, 30, 200, 1000, -200, -40, -1])
def test_a_truncated_file_is_named_and_said_damaged(saved, tmp_path, size):
    _, data, _, _ = saved
    path = tmp_path / "cut.npz"
    path.write_bytes(data[:size])
    message = _load_error(path)
    assert message.startswith(f"{path}: ")
    if size == 0:
        assert message == f"{path}: not a parallel_adaptive result file: the file is empty"
    elif 0 < size < 4:
        assert message == f"{path}: not a parallel_adaptive result file: it is not an .npz archive"
    else:
        assert message.startswith(f"{path}: the archive is damaged (truncated or corrupted): ")


def test_flipped_bytes_raise_the_error_or_load_the_same_result(saved, tmp_path):
    """A bit flipped anywhere: either the archive's checks catch it, or it changed nothing read."""
    original, data, _, _ = saved
    reference = pa.load_result(original)
    path = tmp_path / "flipped.npz"
    rng = np.random.default_rng(3)
    caught = 0
    for position in rng.choice(len(data), 150, replace=False):
        damaged = bytearray(data)
        damaged[position] ^= 1 << int(rng.integers(8))
        path.write_bytes(bytes(damaged))
        try:
            loaded = pa.load_result(path)
        except ResultFileError as error:
            assert str(error).startswith(f"{path}: ")
            caught += 1
            continue
        for name in ("t", "q", "v", "x", "x_dot", "tau", "x_desired", "energy"):
            assert np.array_equal(getattr(loaded, name), getattr(reference, name)), (position, name)
        assert loaded.meta == reference.meta and loaded.status == reference.status
    assert caught > 100


@pytest.mark.parametrize(("kind", "message"), [
    ("missing", "no such result file"),
    ("folder", "is a folder, not a result file"),
    ("text", "not a parallel_adaptive result file: it is not an .npz archive"),
    ("npy", "not a parallel_adaptive result file: it is not an .npz archive"),
    ("foreign", "not a parallel_adaptive result file: it has no header array (arrays: q, t)"),
    ("objects", "not a parallel_adaptive result file: it holds Python objects"),
])
def test_files_that_are_not_results(tmp_path, kind, message):
    path = tmp_path / "thing.npz"
    if kind == "folder":
        path.mkdir()
    elif kind == "text":
        path.write_text("t, q\n0, 1\n")
    elif kind == "npy":
        np.save(tmp_path / "thing.npy", np.zeros(3))
        (tmp_path / "thing.npy").rename(path)
    elif kind == "foreign":
        np.savez(path, t=np.zeros(3), q=np.zeros((3, 4)))
    elif kind == "objects":
        np.savez(path, header=np.array([{"a": 1}], dtype=object))
    assert _load_error(path) == f"{path}: {message}"


@pytest.mark.skipif(os.name == "nt" or os.geteuid() == 0, reason="file permissions do not bind this user")
def test_an_unreadable_file(saved, tmp_path):
    path = tmp_path / "locked.npz"
    shutil.copy(saved[0], path)
    path.chmod(0)
    assert _load_error(path) == f"{path}: cannot read the result file (Permission denied)"


KEYS = "format, message, meta, status"


@pytest.mark.parametrize(("edit", "message"), [
    (lambda h: h.pop("status"), f"its header lacks status; a result header has {KEYS}"),
    (lambda h: (h.pop("meta"), h.pop("message")), f"its header lacks message, meta; a result header has {KEYS}"),
    (lambda h: h.update(notes="x"), f"its header has unknown key(s) notes; a result header has {KEYS}"),
    (lambda h: h.update(status=3), "header key 'status' must be a string, got 3"),
    (lambda h: h.update(meta=[1, 2]), "header key 'meta' must be a JSON object, got [1, 2]"),
    (lambda h: h.update(format="1"), "header key 'format' must be an integer, got '1'"),
    (lambda h: h.update(format=True), "header key 'format' must be an integer, got True"),
    (lambda h: h.update(message=None), "header key 'message' must be a string, got None"),
    (lambda h: h.update(status="fine"), "header status 'fine' is not one of completed, singularity, "
                                        "assembly_failed, diverged, interrupted"),
    (lambda h: h.update(format=2), "format 2 is not supported; this version of parallel_adaptive reads format 1"),
])
def test_a_malformed_header_is_named(saved, tmp_path, edit, message):
    _, _, header, arrays = saved
    header = json.loads(json.dumps(header))
    edit(header)
    path = _written(tmp_path, header, arrays)
    assert _load_error(path) == f"{path}: {message}"


@pytest.mark.parametrize(("header", "message"), [
    (np.array("{not json"), "its header is not valid JSON (Expecting property name enclosed in double quotes: "
                            "line 1 column 2 (char 1))"),
    (np.array("[1, 2]"), "its header is a JSON list, not an object"),
    (np.array([1.0, 2.0]), "its header is not a JSON text"),
])
def test_a_header_that_is_not_a_json_object(saved, tmp_path, header, message):
    path = tmp_path / "bad.npz"
    np.savez(path, header=header, **saved[3])
    assert _load_error(path) == f"{path}: {message}"


@pytest.mark.parametrize(("edit", "message"), [
    (lambda a: a.pop("tau"), "it lacks the array(s) tau"),
    (lambda a: a.update(extra=np.zeros(3)), "unknown array(s) extra; a result has t, q, v, x, x_dot, tau, "
                                            "x_desired, energy, estimates and signal_<name>"),
    (lambda a: a.update(q=a["q"][:-1]), "array 'q' has 20 samples but t has 21"),
    (lambda a: a.update(signal_e=a["signal_e"][:5]), "array 'signal_e' has 5 samples but t has 21"),
    (lambda a: a.update(t=a["t"][:, None]), "array 't' has shape (21, 1), not (samples,)"),
    (lambda a: a.update(energy=a["energy"][:, None]), "array 'energy' has shape (21, 1), not (samples,)"),
    (lambda a: a.update(v=a["v"][:, 0]), "array 'v' has shape (21,), not (samples, columns)"),
    (lambda a: a.update(x_dot=a["x_dot"][:, :1]), "array 'x_dot' has 1 columns but x has 2"),
    (lambda a: a.update(tau=np.zeros((21, 3))), "array 'tau' has 3 columns but meta 'actuated_joints' lists 2"),
    (lambda a: a.update(q=a["q"].astype(str)), "array 'q' holds <U32, not real numbers"),
    (lambda a: a.update(x=a["x"] > 0), "array 'x' holds bool, not real numbers"),
    (lambda a: a.update(t=a["t"][::-1].copy()), "t is not finite and increasing (t[1] = 0.019)"),
    (lambda a: a["t"].__setitem__(4, np.nan), "t is not finite and increasing (t[4] = nan)"),
])
def test_inconsistent_arrays_are_named(saved, tmp_path, edit, message):
    _, _, header, arrays = saved
    arrays = {name: value.copy() for name, value in arrays.items()}
    edit(arrays)
    path = _written(tmp_path, header, arrays)
    assert _load_error(path) == f"{path}: {message}"


def test_view_of_a_damaged_result_is_one_line_and_exit_2(saved, tmp_path, capsys):
    path = tmp_path / "cut.npz"
    path.write_bytes(saved[1][:-100])
    assert main(["view", "five_bar", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: the archive is damaged (truncated or corrupted): ") and err.count("\n") == 1


def test_view_refuses_a_malformed_result_instead_of_replaying_its_arrays(saved, tmp_path, capsys):
    _, _, header, arrays = saved
    path = _written(tmp_path, {**header, "notes": 1}, arrays)
    assert main(["view", "five_bar", str(path)]) == 2
    assert capsys.readouterr().err == f"error: {path}: its header has unknown key(s) notes; a result header has " \
                                      f"{KEYS}\n"


# -- outputs checked before the work ----------------------------------------------------------
def _bad_outputs(tmp_path) -> dict:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.npz").mkdir()
    return {"file as parent": (tmp_path / "afile" / "run.npz", f"{tmp_path / 'afile'} is not a folder"),
            "folder as target": (tmp_path / "adir.npz", "is a folder; give the path of a file to write"),
            "/dev/null/x": (Path("/dev/null/x.npz"), "/dev/null is not a folder")}


@pytest.mark.parametrize("case", ["file as parent", "folder as target", "/dev/null/x"])
def test_simulate_checks_its_output_before_the_run(tmp_path, capsys, monkeypatch, case):
    out, reason = _bad_outputs(tmp_path)[case]
    monkeypatch.setattr(reproduce_module, "run", lambda *a, **k: pytest.fail("the run started"))
    assert main(["simulate", "five_bar", "--duration", "0.01", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"error: --out {out}: {reason}\n" and captured.out == ""


def test_simulate_checks_the_plot_next_to_the_result(tmp_path, capsys, monkeypatch):
    (tmp_path / "run.png").mkdir()
    monkeypatch.setattr(reproduce_module, "run", lambda *a, **k: pytest.fail("the run started"))
    assert main(["simulate", "five_bar", "--out", str(tmp_path / "run.npz"), "--plot"]) == 2
    assert capsys.readouterr().err == f"error: --plot {tmp_path / 'run.png'}: is a folder; give the path of a " \
                                      "file to write\n"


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


def test_reproduce_onto_a_file_is_refused_before_any_run(tmp_path, capsys, monkeypatch):
    out = tmp_path / "results"
    out.write_text("not a folder")
    monkeypatch.setattr(reproduce_module, "run", lambda *a, **k: pytest.fail("a run started"))
    assert main(["reproduce", "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"error: --out {out}: is not a folder; give a folder\n"
    with pytest.raises(OutputError, match=re.escape(f"output folder {out / 'x'}: {out} is not a folder")):
        reproduce_module.reproduce(out / "x")


def test_campaign_output_is_checked_before_any_run(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "campaign"
    argv = ["campaign", "five_bar", "--runs", "1", "--executor", "serial", "--quiet", "--out", str(out)]
    assert main(argv) == 2
    assert capsys.readouterr().err == f"error: --out {out}: {tmp_path / 'afile'} is not a folder\n"


def test_plots_check_their_folder_before_drawing(saved, tmp_path):
    from parallel_adaptive.analysis.plotting import plot_paper_figures, plot_result

    result = pa.load_result(saved[0])
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputError, match=re.escape(f"{tmp_path / 'afile'} is not a folder")):
        plot_paper_figures({"run": result}, "setpoint", tmp_path / "afile" / "figures")
    with pytest.raises(OutputError, match=re.escape("run.png: is a folder")):
        (tmp_path / "run.png").mkdir()
        plot_result(result, tmp_path / "run.png")


# -- a late write that fails keeps the result ------------------------------------------------
def test_simulate_keeps_the_run_when_its_folder_goes_during_the_run(tmp_path, temporary_dir, capsys, monkeypatch):
    folder = tmp_path / "out"
    folder.mkdir()
    real_run = reproduce_module.run

    def run_then_break(*args, **kwargs):
        item = real_run(*args, **kwargs)
        folder.rmdir()
        folder.write_text("the folder became a file")
        return item

    monkeypatch.setattr(reproduce_module, "run", run_then_break)
    assert main(["simulate", "five_bar", "--duration", "0.02", "--out", str(folder / "run.npz"), "--plot"]) == 2
    captured = capsys.readouterr()
    (fallback,) = temporary_dir.iterdir()
    assert captured.err == (f"error: cannot write {folder / 'run.npz'}: cannot make the folder {folder} (File exists)"
                            f"; it and the outputs after it were written to {fallback}{os.sep} instead\n")
    assert f"saved        {fallback / 'run.npz'}" in captured.out and "rms |e|" in captured.out
    assert pa.load_result(fallback / "run.npz").t[-1] == pytest.approx(0.02)
    assert (fallback / "run.png").read_bytes()[:4] == b"\x89PNG"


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
    from parallel_adaptive.analysis.plotting import plot_result

    renames = []
    real_replace = os.replace

    def spy(source, destination):
        renames.append((Path(source), Path(destination)))
        real_replace(source, destination)

    monkeypatch.setattr(files.os, "replace", spy)
    result = pa.load_result(saved[0])
    written = [result.save(tmp_path / "run.npz"), plot_result(result, tmp_path / "run.png")]
    metrics = pa.compute_metrics(result, five_bar)
    written += reproduce_module.write_metrics_table([("setpoint", "pd", metrics)], tmp_path)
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


# -- stream_to when the run raises ------------------------------------------------------------
@pytest.mark.parametrize("error", [RuntimeError("sensor lost"), KeyboardInterrupt()])
def test_a_streamed_run_that_raises_keeps_its_samples_and_no_parts(five_bar, tmp_path, error):
    def controller(t, q, v):
        if t > 0.0105:
            raise error
        return np.zeros(2)

    with pytest.raises(type(error)) as caught:
        pa.simulate(five_bar, controller, duration=0.05, dt=DT, progress=False, stream_to=tmp_path / "run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]
    kept = pa.load_result(tmp_path / "run.npz")
    assert len(kept) == 11 and kept.t[-1] == pytest.approx(0.010)
    assert kept.status == "interrupted" and not kept.completed
    reason = f": {error}" if str(error) else ""
    assert kept.message == f"{type(error).__name__} at t = 0.0110 s{reason}"
    if sys.version_info >= (3, 11):
        assert caught.value.__notes__ == [f"the 11 samples recorded before it are saved in {tmp_path / 'run.npz'} "
                                          "(status 'interrupted')"]


def test_a_streamed_run_that_raises_before_any_sample_leaves_nothing(five_bar, tmp_path):
    def controller(t, q, v):
        raise RuntimeError("no torque")

    with pytest.raises(RuntimeError, match="no torque"):
        pa.simulate(five_bar, controller, duration=0.01, dt=DT, progress=False, stream_to=tmp_path / "run.npz")
    assert list(tmp_path.iterdir()) == []


def test_stream_to_is_checked_before_the_run(five_bar, tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputError, match=re.escape(f"stream_to {tmp_path / 'afile' / 'run.npz'}: "
                                                    f"{tmp_path / 'afile'} is not a folder")):
        pa.simulate(five_bar, zero_torque, duration=0.01, dt=DT, progress=False, stream_to=tmp_path / "afile" / "run")
