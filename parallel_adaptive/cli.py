"""Command line: ``python -m parallel_adaptive COMMAND ...``.

Every bad input is printed as one line on stderr, and the program exits with
status 2: an error of the library's family as ``error: <message>``, a malformed
command line (an unknown option, a missing or malformed argument) as
``error: <message> (see <command> --help)``, without the usage block. Outputs
(``--out``) are checked before any work; an output that still cannot be written
at the end goes, with the ones after it, to a new folder in the temporary
directory, which the error line names. Output read by a program that stops
early (``... | head -1``) ends the command quietly, with status 1.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from .exceptions import InvalidInputError, ParallelAdaptiveError
from .files import Outputs, check_output_file, check_output_folder
from .native_output import one_line

if TYPE_CHECKING:
    from types import SimpleNamespace

    from .description.scenarios import Scenario
    from .kinematics.robot import ParallelRobot
    from .references import ReferenceSample
    from .simulation.results import SimulationResult
    from .simulation.simulate import Measurement
    from .viewer.viewer import Viewer


def _info(args: argparse.Namespace) -> int:
    from .kinematics.robot import load_robot
    from .model.units import ACTUATOR_UNITS

    robot = load_robot(args.robot, parameters=args.parameters)
    q = robot.default_configuration()
    margins = robot.singularity_margins(q)
    model = robot.model
    print(f"robot        {robot.name}  ({robot.description.path.name}, parameters '{robot.parameter_set}')")
    print(f"summary      {robot.description.summary or '-'}")
    sizes = f"tree: nq = {model.nq}, nv = {model.nv}, constraints = {robot.n_constraints}"
    print(f"DOF          {robot.n_active}  ({sizes})")
    print(f"active       {', '.join(robot.active_joints)}")
    if robot.redundant_joints:
        print(f"redundant    {', '.join(robot.redundant_joints)}  ({robot.n_actuators} actuators for "
              f"{robot.n_active} DOF: torques distributed by minimum norm)")
    units = robot.units
    kinds = {}
    for joint, kind, unit in zip(robot.actuated_joints, units.actuators, units.effort_units, strict=True):
        kinds.setdefault((kind, unit), []).append(joint)
    print("actuators    " + "; ".join(
        f"{kind} ({', '.join(ACTUATOR_UNITS[kind])}): {', '.join(joints)}" for (kind, _), joints in kinds.items()))
    unactuated = [joint for joint in robot.passive_joints if joint not in robot.redundant_joints]
    print(f"passive      {', '.join(unactuated) or '-'}")
    if robot.locked_coordinates:
        print(f"idle         {len(robot.locked_coordinates)} idle motion(s), locked at: "
              f"{', '.join(robot.locked_coordinates)}")
    if robot.closures:
        for closure in robot.closures:
            rows = [f"t{'xyz'[r]}" for r in closure.translation_rows]
            rows += [f"r{'xyz'[r]}" for r in closure.rotation_rows]
            joined = f"{closure.frames[0]} = {closure.frames[1]}"
            print(f"closure      {closure.name}: {joined}  ({closure.kind}: {' '.join(rows)})")
    else:
        print("closures     none (serial: P = I)")
    if robot.task_dim:
        frame = model.frames[robot.ee_frame_id].name
        if robot.pose_task:
            coordinates = "pose: position p [m], orientation R [rad]"
        else:
            coordinates = ", ".join(units.coordinate_label(row) for row in range(len(units.task)))
        print(f"task         {coordinates} of frame {frame}")
        if robot.pose_task:
            import pinocchio as pin

            placement = robot.end_effector_placement(q)
            print(f"p default    {np.array2string(placement.translation, precision=5)} m")
            print(f"R default    rotation vector {np.array2string(pin.log3(placement.rotation), precision=5)} rad")
        else:
            print(f"x default    {np.array2string(robot.end_effector(q), precision=5)}  "
                  f"[{', '.join(units.task_units)}]")
    else:
        print("task         none (no end_effector in the sidecar)")
    names = ", ".join(f"{n} = {v:.4g}" for n, v in robot.parameters.items())
    print(f"lengths      {names or '-'}")
    print(f"q default    {np.array2string(q, precision=4)}  (Pinocchio order: "
          f"{', '.join(model.names[j] for j in range(1, model.njoints) if model.joints[j].nv)})")
    print(f"singularity  sigma_min(A_p) = {margins.parallel:.4g}   sigma_min(J_T) = {margins.task:.4g}")
    return 0


def _plain_motion(path: str) -> SimpleNamespace | None:
    """The arrays t, q (and x_desired) of an npz file, or None when it has no t and q."""
    from types import SimpleNamespace

    try:
        with np.load(path, allow_pickle=False) as arrays:
            fields = {name: arrays[name] for name in ("t", "q", "x_desired") if name in arrays.files}
    except Exception as error:  # zipfile, zlib, numpy: a damaged archive
        raise InvalidInputError(f"cannot read {path}: {type(error).__name__}: {error}") from error
    return SimpleNamespace(**fields) if "t" in fields and "q" in fields else None


def _load_motion(path: str, robot: ParallelRobot) -> SimulationResult | SimpleNamespace:
    """A motion to replay: a result read by ``pa.load_result``, or any npz with arrays t and q.

    Only a readable archive without a result header is read as plain arrays; a
    damaged or malformed result file is refused with ``load_result``'s error.
    """
    from .simulation.results import load_result

    try:
        motion = load_result(path)
    except ParallelAdaptiveError as error:
        motion = _plain_motion(path) if getattr(error, "foreign", False) else None
        if motion is None:
            raise
        return motion
    recorded = getattr(motion, "meta", {}).get("robot")
    if recorded is not None and recorded != robot.name:
        raise InvalidInputError(f"{path} was recorded with robot '{recorded}', not '{robot.name}'")
    return motion


def _open_viewer(robot: ParallelRobot, args: argparse.Namespace, open: bool = False) -> Viewer:
    """A Viewer on ``args.host`` and ``args.port``, its warnings printed as one line each on stderr.

    The warnings are those of an address reachable from the network and of visuals
    that cannot be loaded.
    """
    from .viewer.viewer import Viewer

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        viewer = Viewer(robot, host=args.host, port=args.port, open=open)
    for warning in caught:
        print(f"warning: {one_line(str(warning.message))}", file=sys.stderr, flush=True)
    return viewer


def _view(args: argparse.Namespace) -> int:
    from .kinematics.robot import load_robot

    robot = load_robot(args.robot, parameters=args.parameters)
    motion = _load_motion(args.result, robot) if args.result else None
    with _open_viewer(robot, args, open=args.open) as viewer:
        if viewer.busy_ports:
            busy = ", ".join(str(port) for port in viewer.busy_ports)
            print(f"port(s) {busy} in use; serving on port {viewer.port}")
        if motion is not None:
            viewer.play(motion, speed=args.speed)
        try:
            print(f"viewer       {viewer.url()}  (Ctrl-C to stop)", flush=True)
            viewer.wait()
        except KeyboardInterrupt:  # the way to stop: not an error
            return 0
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .description.scenarios import load_scenario
    from .experiments.reproduce import run
    from .kinematics.robot import load_robot
    from .simulation.results import result_path

    if args.duration is not None and not args.duration > 0:
        raise InvalidInputError(f"--duration must be a positive number of seconds, got {args.duration}")
    out = check_output_file(result_path(args.out, "--out"), "--out")
    if args.plot:
        check_output_file(out.with_suffix(".png"), "--plot")
    truth = load_robot(args.robot, parameters=args.parameters)
    scenario = load_scenario(truth, args.scenario)
    viewer, on_sample = _live_view(truth, scenario, args) if args.meshcat else (None, None)
    try:
        item = run(truth, scenario, args.controller, args.duration, on_sample=on_sample)
    finally:
        if viewer is not None:
            viewer.close()
    print(f"run          {truth.name} / {scenario.name} / {args.controller}  (plant '{truth.parameter_set}', "
          f"model '{scenario.adaptation.nominal}'), {item.wall_time:.1f} s wall time")
    print(item.metrics.summary())
    outputs = Outputs(out.parent)
    path = outputs.write(lambda folder: item.result.save(folder / out.name))
    print(f"saved        {path}")
    if args.plot:
        from .analysis.plotting import plot_result

        figure = outputs.write(lambda folder: plot_result(item.result, folder / path.with_suffix(".png").name,
                                                          name=args.controller))
        print(f"plot         {figure}")
    outputs.finish()
    if not item.result.completed:
        print(f"warning: the run stopped early: {one_line(item.result.message)}", file=sys.stderr)
    return 0


def _live_view(robot: ParallelRobot, scenario: Scenario,
               args: argparse.Namespace) -> tuple[Viewer, Callable[[Measurement, ReferenceSample | None], None]]:
    """A viewer and a callback that shows the run as it is computed, with the scenario's target or path.

    The callback draws at most 30 frames per simulated second.
    """
    import numpy as np

    from .references import SetPoint

    viewer = _open_viewer(robot, args)
    print(f"meshcat      {viewer.url()}  (live view of the run)", flush=True)
    reference = scenario.reference
    if isinstance(reference, SetPoint):
        viewer.show_target(reference.target)
    else:
        duration = args.duration or scenario.duration
        viewer.show_path([reference.evaluate(t).position for t in np.linspace(0.0, duration, 400)])  # SE3s of a pose
    last = [-1.0]

    def on_sample(measurement: Measurement, sample: ReferenceSample | None) -> None:
        if measurement.t - last[0] >= 1.0 / 30.0:
            last[0] = measurement.t
            viewer.display(measurement.q)

    return viewer, on_sample


def _reproduce(args: argparse.Namespace) -> int:
    from .experiments.reproduce import format_grouped_tables, format_metrics_text, metrics_rows, reproduce

    if args.duration is not None and not args.duration > 0:
        raise InvalidInputError(f"--duration must be a positive number of seconds, got {args.duration}")
    if not args.time_constant >= 0:
        raise InvalidInputError(f"--time-constant must be a number of seconds >= 0, got {args.time_constant}")
    if not args.x_noise >= 0:
        raise InvalidInputError(f"--x-noise must be a standard deviation >= 0 [m], got {args.x_noise}")
    check_output_folder(args.out, "--out")
    if args.doc is not None:
        from .experiments.results_doc import check_doc_target

        check_doc_target(args.doc)
    runs = reproduce(args.out, args.duration, log=lambda line: print(line, flush=True), long=args.long,
                     measurement=args.measurement, time_constant=args.time_constant, x_noise=args.x_noise,
                     save_runs=args.save_runs)
    runs = [r for r in runs if r.variant is None or r.variant.group != "long"]
    rows = metrics_rows([(r.scenario, r.controller, r.metrics) for r in runs])
    groups = {r.controller: r.variant.group for r in runs if r.variant is not None}
    print()
    if args.markdown:
        print(format_grouped_tables(rows, groups), end="")
    else:
        for group in dict.fromkeys(groups.get(row["controller"], "comparison") for row in rows):
            print(f"{group}:")
            print(format_metrics_text([row for row in rows if groups.get(row["controller"], "comparison") == group]))
    print(f"written to   {args.out}/ ({_reproduce_outputs(args)})")
    if args.doc is not None:
        from .experiments.results_doc import write_results_doc

        written = write_results_doc(args.out, args.doc)
        print(f"doc          {written[0]} (its data and figures: {', '.join(str(p) for p in written[1:])})")
    return 0


def _reproduce_outputs(args: argparse.Namespace) -> str:
    """What ``reproduce`` wrote into its folder, for the summary line."""
    written = ["figures *.png", "metrics.csv", "metrics.md", "metrics.json", "details.json"]
    if args.long:
        written.append("long_metrics.json")
    if args.save_runs != "none":
        written.append(f"runs *.npz ({'every run' if args.save_runs == 'all' else f'the {args.save_runs} group'})")
    return ", ".join(written)


def _add_run_commands(commands: argparse._SubParsersAction[_Parser]) -> None:
    """The ``simulate`` and ``reproduce`` commands."""
    from .controllers.registry import CONTROLLERS

    simulate = commands.add_parser("simulate", help="simulate a scenario of a robot with a controller; print metrics")
    simulate.add_argument("robot", help="robot name in robots/ or path to a sidecar")
    simulate.add_argument("--controller", choices=CONTROLLERS, default="backstepping",
                          help="control law (default: backstepping); the controller knows only the scenario's "
                               "nominal parameter set")
    simulate.add_argument("--scenario", default=None, help="scenario of the sidecar (default: its scenarios.default)")
    simulate.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    simulate.add_argument("--out", required=True, help="result file to write (.npz, added when the name has no suffix)")
    simulate.add_argument("--plot", action="store_true", help="also write an overview figure next to it (.png)")
    simulate.add_argument("--parameters", default="actual", help="parameter set of the true plant (default: actual)")
    simulate.add_argument("--meshcat", action="store_true",
                          help="stream the run live to a meshcat view in the browser (prints its URL)")
    simulate.add_argument("--host", default="127.0.0.1",
                          help="address of the live view (default 127.0.0.1; another address exposes it to the "
                               "network, without authentication)")
    simulate.add_argument("--port", type=int, default=None,
                          help="port of the live view (default: the first free one from 7000)")
    simulate.set_defaults(run=_simulate)
    reproduce = commands.add_parser(
        "reproduce", help="the paper's comparison: five-bar set point and circle, backstepping and its contrast"
    )
    reproduce.add_argument("--out", default="results", help="output folder (default: results/)")
    reproduce.add_argument("--duration", type=float, default=None,
                           help="simulated time of every run [s] (default: each scenario's)")
    reproduce.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    reproduce.add_argument("--long", action="store_true",
                           help="also run both laws for 80 s on each scenario (long_*.png, long_metrics.json)")
    reproduce.add_argument("--measurement", choices=("ideal", "filtered"), default="ideal",
                           help="what the controllers measure of the task velocity: ideal (the plant's xdot, the "
                                "default) or filtered (from the measured x: backward difference through a first-order "
                                "low-pass); the measurement group of variants keeps its own")
    reproduce.add_argument("--time-constant", type=float, default=0.005,
                           help="time constant of the filter of --measurement filtered [s] (default 0.005)")
    reproduce.add_argument("--x-noise", type=float, default=0.0,
                           help="standard deviation of white noise on the measured x [m] (default 0)")
    reproduce.add_argument("--save-runs", choices=("comparison", "all", "none"), default="comparison",
                           help="which runs to save as .npz (default: the comparison's)")
    reproduce.add_argument("--doc", default=None,
                           help="also write the results page (e.g. docs/results.md) from this run, with its data "
                                "(<doc>/../results/*.json) and figures (<doc>/../images/results/)")
    reproduce.set_defaults(run=_reproduce)


def _add_campaign_command(commands: argparse._SubParsersAction[_Parser]) -> None:
    """The ``campaign`` command (robustness campaigns, parallel_adaptive.experiments.campaigns)."""
    from .experiments.campaigns.command import add_campaign_command

    add_campaign_command(commands)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit status 2), without the usage block.

    Its sub-command parsers are of the same class (argparse makes them with the
    class of the parser that holds them).
    """

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {one_line(message)} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m parallel_adaptive``, with every sub-command."""
    parser = _Parser(prog="python -m parallel_adaptive", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="describe a robot: DOF, joints, closures, task, singularity margins")
    info.add_argument("robot", help="robot name in robots/ or path to a sidecar")
    info.add_argument("--parameters", default="actual", help="parameter set (default: actual)")
    info.set_defaults(run=_info)
    _add_run_commands(commands)
    _add_campaign_command(commands)
    view = commands.add_parser("view", help="show a robot (and replay a result) in the browser with meshcat")
    view.add_argument("robot", help="robot name in robots/ or path to a sidecar")
    view.add_argument("result", nargs="?", help="result file (.npz with t and q) to replay")
    view.add_argument("--parameters", default="actual", help="parameter set (default: actual)")
    view.add_argument("--host", default="127.0.0.1",
                      help="address to serve on (default: 127.0.0.1, this machine only; another address exposes "
                           "the viewer, unauthenticated, to the network)")
    view.add_argument("--port", type=int, default=None, help="web port (default: the first free one from 7000)")
    view.add_argument("--speed", type=float, default=1.0, help="replay speed (default: 1)")
    view.add_argument("--open", action="store_true", help="open the page in the web browser")
    view.set_defaults(run=_view)
    for command in commands.choices.values():  # an unknown option is told with its command's help
        command.set_defaults(command_parser=command)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (``sys.argv[1:]`` if None); returns the exit status.

    A malformed command line exits (``SystemExit``) with status 2 after one line on
    stderr; an error of the library's family returns 2 after one line on stderr.

    Args:
        argv: The arguments after the program's name.

    Returns:
        0 on success, 2 after an error of the library's family, 130 after an
        interruption (Ctrl-C; ``view`` is stopped that way and returns 0), 1
        when the reader of stdout went away (``... | head -1``), without a message.

    Raises:
        SystemExit: A malformed command line (status 2), or ``--help`` (status 0).
    """
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        getattr(args, "command_parser", parser).error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        status = args.run(args)
        sys.stdout.flush()  # here, so that a closed pipe is told apart below, not at exit
    except ParallelAdaptiveError as error:
        print(f"error: {one_line(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader of stdout went away (``| head``): stop quietly
        _silence_stdout()
        return 1
    return status


def _silence_stdout() -> None:
    """Point stdout at the null device, so that Python's flush at exit does not fail on a closed pipe.

    As the Python documentation recommends for ``BrokenPipeError`` (see the ``signal``
    module's "Note on SIGPIPE").
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no file descriptor (a replaced sys.stdout): nothing to flush there
        pass


if __name__ == "__main__":
    sys.exit(main())
