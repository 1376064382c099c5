"""Shared fixtures: the robots found in robots/ and random assembled configurations.

Every folder of robots/ that holds a YAML sidecar is tested, so a robot added
there is covered by the parametrized tests without editing them.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from parallel_adaptive import ConvergenceError, SingularityError, load_robot

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"

#: Random assembled configurations drawn per robot, and the attempts allowed.
N_CONFIGURATIONS = 10
MAX_DRAWS = 60
#: Half-width of the uniform perturbation of the active coordinates.
REVOLUTE_PERTURBATION = 0.15  # [rad]
PRISMATIC_PERTURBATION = 0.02  # [m]


def _has_sidecar(folder: Path) -> bool:
    return any(folder.glob("*.yaml")) or any(folder.glob("*.yml"))


ROBOT_NAMES = sorted(p.name for p in ROBOTS_DIR.iterdir() if p.is_dir() and _has_sidecar(p))


@pytest.fixture(params=ROBOT_NAMES)
def robot_name(request) -> str:
    return request.param


@cache
def shipped_robot(name: str):
    """The robot of robots/<name> with its default parameter set, loaded once.

    Tests must not modify it (``with_parameters`` returns a copy).
    """
    return load_robot(name)


@pytest.fixture
def robot(robot_name):
    return shipped_robot(robot_name)


def _perturbation_amplitudes(robot) -> np.ndarray:
    model = robot.model
    amplitudes = []
    for name in robot.active_joints:
        shortname = model.joints[model.getJointId(name)].shortname()  # JointModelPX, JointModelRZ, ...
        prismatic = shortname.startswith("JointModelP")
        amplitudes.append(PRISMATIC_PERTURBATION if prismatic else REVOLUTE_PERTURBATION)
    return np.array(amplitudes)


@cache
def _assembled_configurations(robot, count: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    q0 = robot.default_configuration()
    qa0 = q0[robot.idx_q_active]
    amplitudes = _perturbation_amplitudes(robot)
    found = []
    for _ in range(MAX_DRAWS):
        qa = qa0 + rng.uniform(-1.0, 1.0, robot.n_active) * amplitudes
        try:
            found.append(robot.forward_kinematics(qa, q0))
        except (SingularityError, ConvergenceError):
            continue
        if len(found) == count:
            break
    if len(found) < count:
        raise AssertionError(
            f"only {len(found)} of {MAX_DRAWS} random draws near the default configuration of '{robot.name}' "
            "assembled; "
            f"{count} are needed"
        )
    return tuple(found)


def assembled_configurations(robot, count: int = N_CONFIGURATIONS, seed: int = 20240611) -> list[np.ndarray]:
    """``count`` assembled configurations near the default one, reproducibly.

    The default configuration's active coordinates are perturbed uniformly
    (±0.15 rad, ±0.02 m) with a seeded generator and the mechanism is assembled
    by forward kinematics warm-started at the default configuration; draws that
    raise SingularityError or ConvergenceError are skipped, but ``count``
    successes are required.
    """
    return [q.copy() for q in _assembled_configurations(robot, count, seed)]
