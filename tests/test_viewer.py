"""The meshcat viewer: scene content, replay, networking, clean-up, and a real browser.

The browser tests load the page in headless Chromium and look at the screenshot;
they are skipped when the ``chromium`` binary is missing.
"""

from __future__ import annotations

import base64
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import umsgpack
from PIL import Image

import parallel_adaptive as pa
from parallel_adaptive import cli
from parallel_adaptive.viewer import process as _viewer_process
from parallel_adaptive.viewer import scene, visuals
from parallel_adaptive.viewer import viewer as visualization

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="the chromium binary is not installed")
REPO = Path(__file__).resolve().parent.parent


# -- helpers -------------------------------------------------------------------
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def alive(pid: int) -> bool:
    """True while the process exists and is not a zombie."""
    if Path("/proc/self/stat").is_file():
        try:
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except OSError:
            return False
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return True


def wait_gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not alive(pid):
            return True
        time.sleep(0.05)
    return False


def scene_commands(viewer) -> list[dict]:
    """The commands the server would send to a browser that connects now."""
    html = viewer._vis.static_html()
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def circle_motion(robot, n: int = 61, duration: float = 2.0, radius: float = 0.03):
    """A fake result: the end-effector around a small circle, assembled by inverse kinematics."""
    q = robot.default_configuration()
    x0 = robot.end_effector(q)
    t = np.linspace(0.0, duration, n)
    angle = 2 * np.pi * t / duration
    x_desired = x0 + radius * np.c_[np.cos(angle) - 1.0, np.sin(angle)]
    qs = []
    for x in x_desired:
        q = robot.inverse_kinematics(x, q)
        qs.append(q)
    return SimpleNamespace(t=t, q=np.array(qs), x_desired=x_desired)


def screenshot(url: str, path: Path, timeout: float = 120.0) -> Image.Image:
    """Load ``url`` in headless Chromium and return its screenshot."""
    with tempfile.TemporaryDirectory() as profile:
        command = [
            CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run", f"--user-data-dir={profile}", "--virtual-time-budget=8000",
            f"--screenshot={path}", "--window-size=800,600", url,
        ]
        run = subprocess.run(command, capture_output=True, timeout=timeout)
    if not path.is_file():
        tail = run.stderr.decode("utf-8", "replace")[-2000:]
        pytest.fail(f"chromium wrote no screenshot (exit code {run.returncode}): {tail}")
    with Image.open(path) as image:
        return image.convert("RGB").copy()


def rod_pixels(image: Image.Image) -> np.ndarray:
    """Mask of pixels of the rods' blue (any shade), which the background never has."""
    rgb = np.asarray(image, dtype=int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (b - r > 60) & (b - g > 30)


@pytest.fixture(scope="module")
def five_bar():
    return pa.load_robot("five_bar")


@pytest.fixture
def viewer(five_bar):
    view = pa.Viewer(five_bar, port=free_port())
    pid = view._server.process.pid
    yield view
    view.close()
    assert wait_gone(pid), "the viewer's server process is still running after close()"


# -- without a browser ---------------------------------------------------------------
def test_url_is_on_loopback_and_close_stops_the_server(five_bar):
    port = free_port()
    with pa.Viewer(five_bar, port=port) as view:
        pid = view._server.process.pid
        assert view.url() == f"http://127.0.0.1:{port}/static/"
        assert view.port == port and view.running and alive(pid)
    assert not view.running
    assert wait_gone(pid)
    view.close()  # a second close is harmless


def test_ctrl_c_ends_wait_with_keyboard_interrupt_and_restores_the_handler(viewer):
    handler = signal.getsignal(signal.SIGINT)
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            viewer.wait(poll=0.05)
    finally:
        timer.cancel()
    assert signal.getsignal(signal.SIGINT) is handler
    assert viewer.running  # the server keeps serving until the viewer is closed


def test_scene_holds_rods_joints_closure_and_end_effector(viewer, five_bar):
    paths = {c["path"] for c in scene_commands(viewer) if c["type"] == "set_object"}
    base = "/meshcat/parallel_adaptive/robot"
    for joint, rod in (("01_A", "rod_AB"), ("02_B", "rod_BC"), ("03_E", "rod_DE"), ("04_D", "rod_CD")):
        assert f"{base}/{joint}/{rod}" in paths
        assert f"{base}/{joint}/joint" in paths
    assert f"{base}/02_B/closure_C_0" in paths and f"{base}/04_D/closure_C_1" in paths
    assert f"{base}/02_B/end_effector" in paths


def test_rods_follow_changed_lengths(five_bar):
    longer = five_bar.with_parameters(l11=0.25)
    rods = {p.name: p for p in scene.robot_parts(longer) if p.name.startswith("rod_")}
    assert rods["rod_AB"].size[0] == pytest.approx(0.25)
    assert rods["rod_BC"].size[0] == pytest.approx(five_bar.parameters["l12"])
    np.testing.assert_allclose(rods["rod_AB"].placement[:3, 3], [0.125, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("name", ["five_bar", "double_pendulum", "three_rrr", "delta_ss"])
def test_every_robot_has_parts(name):
    robot = pa.load_robot(name)
    parts = scene.robot_parts(robot)
    assert sum(p.name == "joint" for p in parts) == sum(1 for j in list(robot.model.joints)[1:] if j.nv)
    assert any(p.name == "end_effector" for p in parts)
    assert sum(p.name.startswith("closure_") for p in parts) == 2 * len(robot.closures)


def test_gravity_points_down_the_screen(five_bar):
    rotation = scene.up_rotation(five_bar)  # gravity along -y in the five-bar's world
    np.testing.assert_allclose(rotation @ np.array([0.0, -1.0, 0.0]), [0.0, 0.0, -1.0], atol=1e-12)


def test_target_fills_missing_coordinates_from_the_end_effector(viewer, five_bar):
    ee = viewer.end_effector_position()
    np.testing.assert_allclose(viewer.task_points([0.1, 0.2]), [[0.1, 0.2, ee[2]]])
    viewer.show_target([0.1, 0.2])
    viewer.show_path([[0.1, 0.2], [0.12, 0.21], [0.14, 0.2]])
    commands = [c for c in scene_commands(viewer) if c["type"] == "set_object"]
    kinds = {c["path"].rsplit("/", 1)[1]: c["object"]["object"]["type"] for c in commands}
    assert kinds["target"] == "Mesh" and kinds["path"] == "Line"
    with pytest.raises(pa.InvalidInputError, match=r"must have shape \(2,\) or \(N, 2\), got shape \(3,\)"):
        viewer.show_target([0.1, 0.2, 0.3])


def test_play_builds_an_animation_and_a_trail(viewer, five_bar):
    motion = circle_motion(five_bar)
    viewer.play(motion, speed=2.0, fps=30)
    commands = scene_commands(viewer)
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {a["path"]: a["clip"] for a in animations[0]["animations"]}
    joint_clip = clips["/meshcat/parallel_adaptive/robot/01_A"]
    times = [key["time"] for key in joint_clip["tracks"][0]["keys"]]
    assert times == list(range(31))  # 2 s at twice real time and 30 frames per second
    assert "/meshcat/parallel_adaptive/target" in clips
    lines = {c["path"]: c for c in commands if c["type"] == "set_object"}
    assert lines["/meshcat/parallel_adaptive/trail"]["object"]["object"]["type"] == "Line"
    np.testing.assert_allclose(viewer.q, motion.q[-1])


def test_play_accepts_a_result_without_reference(viewer, five_bar):
    motion = circle_motion(five_bar, n=5)
    viewer.play(SimpleNamespace(t=motion.t, q=motion.q))


def test_play_rejects_objects_that_are_not_results(viewer, five_bar):
    with pytest.raises(pa.InvalidInputError, match="needs an object with arrays t .* has no q"):
        viewer.play(SimpleNamespace(t=np.zeros(3)))
    with pytest.raises(pa.InvalidInputError, match=r"result.q shape \(T, 4\); got \(3,\) and \(3, 2\)"):
        viewer.play(SimpleNamespace(t=np.zeros(3), q=np.zeros((3, 2))))
    with pytest.raises(pa.InvalidInputError, match="speed must be a positive number"):
        viewer.play(circle_motion(five_bar, n=3), speed=0.0)


def test_a_port_in_use_is_a_clear_error(five_bar):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(pa.ViewerError) as caught:
            pa.Viewer(five_bar, port=port)
    assert str(caught.value) == (
        f"port {port} on 127.0.0.1 is in use (another viewer or program listens there); "
        "choose another port, or leave the port out to take the first free one"
    )
    assert caught.value.port == port


def test_without_a_port_the_next_free_one_is_taken(five_bar, monkeypatch):
    for _ in range(20):  # a busy port whose next port is free
        busy = socket.socket()
        busy.bind(("127.0.0.1", 0))
        busy_port = busy.getsockname()[1]
        with socket.socket() as probe:
            try:
                probe.bind(("127.0.0.1", busy_port + 1))
                break
            except OSError:
                busy.close()
    with busy:
        busy.listen()
        monkeypatch.setattr(_viewer_process, "DEFAULT_FIRST_PORT", busy_port)
        with pa.Viewer(five_bar) as view:
            assert view.busy_ports == [busy_port]
            assert view.port > busy_port


def test_an_address_that_is_not_local_is_a_clear_error(five_bar):
    with pytest.raises(pa.ViewerError, match=r"cannot serve the viewer on 192\.0\.2\.1:auto"):
        pa.Viewer(five_bar, host="192.0.2.1")  # TEST-NET-1: never an address of this machine


@pytest.mark.parametrize("ending", ["exit", "kill"])
def test_no_server_is_left_when_the_program_ends(ending):
    script = textwrap.dedent(f"""
        import os, signal, sys
        import parallel_adaptive as pa
        viewer = pa.Viewer(pa.load_robot("five_bar"))
        print(viewer._server.process.pid, flush=True)
        if {ending!r} == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=REPO)
    pid = int(run.stdout.split()[0])
    assert wait_gone(pid), f"server {pid} survived the program's {ending}"


def test_cli_view_serves_until_interrupted(tmp_path, five_bar):
    motion = circle_motion(five_bar, n=11)
    path = tmp_path / "motion.npz"
    np.savez(path, t=motion.t, q=motion.q)
    port = free_port()
    command = [sys.executable, "-m", "parallel_adaptive", "view", "five_bar", str(path), "--port", str(port)]
    cli = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        line = cli.stdout.readline()
        assert line.startswith(f"viewer       http://127.0.0.1:{port}/static/"), line + cli.stderr.read()
        cli.send_signal(signal.SIGINT)
        assert cli.wait(timeout=20) == 0
    finally:
        if cli.poll() is None:
            cli.kill()
            cli.wait()
        cli.stdout.close()
        cli.stderr.close()
    with socket.socket() as s:  # the port is free again: the server has gone
        s.bind(("127.0.0.1", port))


def test_cli_view_rejects_a_file_without_motion(tmp_path):
    path = tmp_path / "empty.npz"
    np.savez(path, a=np.zeros(3))
    run = subprocess.run([sys.executable, "-m", "parallel_adaptive", "view", "five_bar", str(path)],
                         capture_output=True, text=True, timeout=60, cwd=REPO)
    assert run.returncode == 2
    assert run.stderr.startswith("error: ") and str(path) in run.stderr


# -- mesh confinement -------------------------------------------------------------------
TRIANGLE_STL = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.01 0 0\nvertex 0 0.01 0\nendloop\n" \
    "endfacet\nendsolid t\n"


def robot_with_mesh(root: Path, filename: str, folder: str = "five_bar") -> Path:
    """A copy of the five-bar in ``root/folder`` whose base link is drawn by the mesh ``filename``."""
    robot = root / folder
    shutil.copytree(REPO / "robots" / "five_bar", robot)
    urdf = robot / "five_bar.urdf"
    text = urdf.read_text()
    urdf.write_text(text.replace('<sphere radius="0.008"/>', f'<mesh filename="{filename}"/>', 1))
    return robot / "five_bar.yaml"


def test_a_mesh_inside_the_robot_folder_is_drawn(tmp_path):
    sidecar = robot_with_mesh(tmp_path, "meshes/base.stl")
    (sidecar.parent / "meshes").mkdir()
    (sidecar.parent / "meshes" / "base.stl").write_text(TRIANGLE_STL)
    parts = scene.robot_parts(pa.load_robot(sidecar))
    meshes = [part for part in parts if part.shape == "mesh"]
    assert [Path(part.mesh) for part in meshes] == [(sidecar.parent / "meshes" / "base.stl").resolve()]


def test_package_of_the_robot_folder_is_the_robot_folder(tmp_path):
    sidecar = robot_with_mesh(tmp_path, "package://five_bar/base.stl")
    (sidecar.parent / "base.stl").write_text(TRIANGLE_STL)
    parts = scene.robot_parts(pa.load_robot(sidecar))
    assert [Path(p.mesh) for p in parts if p.shape == "mesh"] == [(sidecar.parent / "base.stl").resolve()]


def test_example_robot_data_meshes_are_found_in_its_installed_package():
    robot = pa.load_robot("double_pendulum")
    meshes = [Path(p.mesh) for p in scene.robot_parts(robot) if p.shape == "mesh"]
    assert len(meshes) == 3 and all(m.is_file() for m in meshes)
    root = visuals.example_robot_data_root()
    assert root is not None and all(m.is_relative_to(root) for m in meshes)


def outside_file(tmp_path: Path) -> Path:
    path = tmp_path / "elsewhere" / "secret.stl"
    path.parent.mkdir()
    path.write_text(TRIANGLE_STL)
    return path


@pytest.mark.parametrize("kind", ["parent", "absolute", "file-url", "package-escape", "symlink"])
def test_a_mesh_outside_the_robot_folder_is_refused(tmp_path, kind):
    secret = outside_file(tmp_path)
    filename = {"parent": "../elsewhere/secret.stl", "absolute": str(secret), "file-url": f"file://{secret}",
                "package-escape": "package://five_bar/../elsewhere/secret.stl", "symlink": "link.stl"}[kind]
    sidecar = robot_with_mesh(tmp_path, filename)
    if kind == "symlink":
        (sidecar.parent / "link.stl").symlink_to(secret)
    robot = pa.load_robot(sidecar)
    urdf = (sidecar.parent / "five_bar.urdf").resolve()
    folder = sidecar.parent.resolve()
    resolved = secret.resolve()
    where = f"outside the package folder {folder}" if kind == "package-escape" else "outside the robot's folder"
    message = (
        f"{urdf}: link 'base': mesh '{filename}' resolves to {resolved}, {where}; meshes are read only from the "
        f"robot's folder ({folder}) and from package://five_bar/..., package://{folder.parent.name}/... (the folder "
        "holding it) and package://example-robot-data/...; copy the mesh into the robot's folder and name it by a "
        "path relative to the URDF"
    )
    with pytest.raises(pa.DescriptionError, match=f"^{re.escape(message)}$"):
        scene.robot_parts(robot)
    with pytest.raises(pa.DescriptionError, match="outside"):
        pa.Viewer(robot, port=free_port())  # refused before any server starts


def test_a_package_searched_up_the_tree_is_refused(tmp_path):
    """package://NAME once found NAME in any folder above the URDF, up to the root."""
    outside_file(tmp_path)
    sidecar = robot_with_mesh(tmp_path, "package://elsewhere/secret.stl")
    with pytest.raises(pa.DescriptionError, match=r"link 'base': mesh 'package://elsewhere/secret\.stl' names the "
                                                  r"package 'elsewhere', which is not a known one; meshes are read"):
        scene.robot_parts(pa.load_robot(sidecar))


def test_a_mesh_outside_a_leg_urdf_names_the_leg_urdf_and_its_link(tmp_path):
    robot = tmp_path / "delta"
    shutil.copytree(REPO / "robots" / "delta", robot)
    leg = robot / "leg.urdf"
    leg.write_text(leg.read_text().replace('<sphere radius="0.012"/>', '<mesh filename="../../x.stl"/>', 1))
    with pytest.raises(pa.DescriptionError, match=f"^{re.escape(str(leg.resolve()))}: link 'leg1_elbow_cross': "
                                                  r"mesh '\.\./\.\./x\.stl' resolves to .*, outside the robot's"):
        scene.robot_parts(pa.load_robot(robot / "delta.yaml"))


def test_a_missing_mesh_inside_the_folder_draws_the_skeleton_with_a_warning(tmp_path):
    sidecar = robot_with_mesh(tmp_path, "meshes/missing.stl")
    with pytest.warns(UserWarning, match=r"missing mesh file\(s\): base: .*missing\.stl\); drawing its joints"):
        parts = scene.robot_parts(pa.load_robot(sidecar))
    assert parts and not [part for part in parts if part.shape == "mesh"]


def test_cli_view_refuses_a_mesh_outside_with_one_line(tmp_path):
    outside_file(tmp_path)
    sidecar = robot_with_mesh(tmp_path, "../elsewhere/secret.stl")
    run = subprocess.run([sys.executable, "-m", "parallel_adaptive", "view", str(sidecar), "--port", str(free_port())],
                         capture_output=True, text=True, timeout=60, cwd=REPO)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("error: ")
    assert "outside the robot's folder" in run.stderr


# -- exposure warning ----------------------------------------------------------------------
@pytest.mark.parametrize("host, loopback", [
    ("127.0.0.1", True), ("127.0.1.1", True), ("::1", True), ("localhost", True), ("::ffff:127.0.0.1", True),
    ("0.0.0.0", False), ("::", False), ("192.168.1.20", False), ("10.0.0.1", False), ("::ffff:10.0.0.1", False),
])
def test_loopback_addresses(host, loopback):
    assert visualization.is_loopback(host) is loopback


def test_a_host_reachable_from_the_network_warns(five_bar, monkeypatch):
    # the server binds 127.0.0.1 (no test listens on the network); the check says it is exposed
    monkeypatch.setattr(visualization, "is_loopback", lambda host: False)
    port = free_port()
    message = (f"the viewer on 127.0.0.1:{port} is reachable from the network without authentication: anyone who "
               "can reach the port sees the scene; serve on 127.0.0.1 (the default) and use an SSH tunnel to watch "
               "from another machine")
    with pytest.warns(visualization.NetworkExposureWarning, match=f"^{re.escape(message)}$"):
        pa.Viewer(five_bar, port=port).close()


def test_the_default_host_does_not_warn(five_bar):
    with warnings.catch_warnings():
        warnings.simplefilter("error", visualization.NetworkExposureWarning)
        pa.Viewer(five_bar, port=free_port()).close()


def test_cli_simulate_meshcat_prints_the_exposure_warning_once(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(visualization, "is_loopback", lambda host: False)
    port = free_port()
    status = cli.main(["simulate", "five_bar", "--duration", "0.01", "--out", str(tmp_path / "run.npz"), "--meshcat",
                       "--port", str(port)])
    assert status == 0
    stderr = capsys.readouterr().err.splitlines()
    assert [line for line in stderr if line.startswith("warning: ")] == [
        f"warning: the viewer on 127.0.0.1:{port} is reachable from the network without authentication: anyone who "
        "can reach the port sees the scene; serve on 127.0.0.1 (the default) and use an SSH tunnel to watch from "
        "another machine"
    ]


def test_a_host_that_is_not_a_string_is_refused(five_bar):
    with pytest.raises(pa.InvalidInputError, match=r"^host must be an address such as '127\.0\.0\.1', got 0$"):
        pa.Viewer(five_bar, host=0)


# -- in a browser -------------------------------------------------------------------
@needs_chromium
def test_browser_draws_the_robot_and_follows_display(viewer, five_bar, tmp_path):
    first = screenshot(viewer.url(), tmp_path / "first.png")
    assert first.size == (800, 600)
    mask = rod_pixels(first)
    assert mask[60:540, 100:700].sum() > 2000, "no robot in the middle of the picture"
    assert mask.sum() == pytest.approx(mask[60:540, 100:700].sum(), rel=0.05), "the robot is not centred"
    corners = np.asarray(first, dtype=int)[[5, 594, 594], [5, 5, 794]]  # top right: meshcat's controls
    assert np.all(corners.min(axis=1) > 150), f"the background is not light: {corners}"

    q = five_bar.default_configuration()
    second_q = five_bar.forward_kinematics(q[five_bar.idx_q_active] + np.array([0.3, 0.3]), q)
    viewer.display(second_q)
    second = screenshot(viewer.url(), tmp_path / "second.png")
    changed = np.abs(np.asarray(first, dtype=int) - np.asarray(second, dtype=int)).sum(axis=2) > 60
    assert changed.sum() > 1000, "the picture did not change with the configuration"
    moved = rod_pixels(second)
    assert moved[60:540, 100:700].sum() > 2000
    assert (mask ^ moved).sum() > 1000


def test_cli_simulate_streams_live_to_meshcat_and_leaves_no_server(tmp_path):
    port = free_port()
    out = tmp_path / "live.npz"
    run = subprocess.run(
        [sys.executable, "-m", "parallel_adaptive", "simulate", "five_bar", "--duration", "0.1",
         "--out", str(out), "--meshcat", "--port", str(port)],
        capture_output=True, text=True, timeout=180,
    )
    assert run.returncode == 0, run.stderr
    assert f"http://127.0.0.1:{port}" in run.stdout
    assert pa.load_result(out).completed
    with socket.socket() as probe:  # the live view's server is gone: the port is free again
        probe.bind(("127.0.0.1", port))
