"""Command line: ``python -m parallel_adaptive COMMAND ...``.

Every error of the library's family is printed as one line on stderr, and the
program exits with status 2.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .exceptions import ParallelAdaptiveError


def _info(args) -> int:
    from .robot import load_robot

    robot = load_robot(args.robot, parameters=args.parameters)
    q = robot.default_configuration()
    margins = robot.singularity_margins(q)
    model = robot.model
    print(f"robot        {robot.name}  ({robot.description.path.name}, parameters '{robot.parameter_set}')")
    print(f"DOF          {robot.n_active}  (tree: nq = {model.nq}, nv = {model.nv}, constraints = {robot.n_constraints})")
    print(f"active       {', '.join(robot.active_joints)}")
    print(f"passive      {', '.join(robot.passive_joints) or '-'}")
    if robot.closures:
        for closure in robot.closures:
            rows = [f"t{'xyz'[r]}" for r in closure.translation_rows] + [f"r{'xyz'[r]}" for r in closure.rotation_rows]
            print(f"closure      {closure.name}: {closure.frames[0]} = {closure.frames[1]}  ({closure.kind}: {' '.join(rows)})")
    else:
        print("closures     none (serial: P = I)")
    if robot.task_dim:
        frame = model.frames[robot.ee_frame_id].name
        x = robot.end_effector(q)
        print(f"task         {', '.join(robot.task_coordinates)} of frame {frame}")
        print(f"x default    {np.array2string(x, precision=5)}")
    else:
        print("task         none (no end_effector in the sidecar)")
    names = ", ".join(f"{n} = {v:.4g}" for n, v in robot.parameters.items())
    print(f"lengths      {names or '-'}")
    print(f"q default    {np.array2string(q, precision=4)}  (Pinocchio order: "
          f"{', '.join(model.names[j] for j in range(1, model.njoints) if model.joints[j].nv)})")
    print(f"singularity  sigma_min(A_p) = {margins.parallel:.4g}   sigma_min(J_T) = {margins.task:.4g}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m parallel_adaptive", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="describe a robot: DOF, joints, closures, task, singularity margins")
    info.add_argument("robot", help="robot name in robots/ or path to a sidecar")
    info.add_argument("--parameters", default="actual", help="parameter set (default: actual)")
    info.set_defaults(run=_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except ParallelAdaptiveError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
