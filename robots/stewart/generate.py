"""Write leg.urdf and platform.urdf of the Stewart platform from the sidecar's URDF parameter set.

The six legs share one URDF, so the set written into it (``nominal``, the design)
must give the six legs the same masses. The script also checks the sidecar's leg
entries (mount positions on the base circle, mount orientations along the legs at
the home pose, the platform's ball-joint orientation) and the initial guess against
that set, and prints the entries it expects when they differ.
Run ``python robots/stewart/generate.py`` after changing the sidecar's values.
"""

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent
LEGS = tuple(f"leg{i}_" for i in range(1, 7))
#: Angles of the base attachments b_i and of the platform attachments a_i [deg]:
#: pairs 30 deg apart around 120 deg spacings, leg i joining b_i to a_i.
BASE_ANGLES = (-15.0, 15.0, 105.0, 135.0, 225.0, 255.0)
PLATFORM_ANGLES = (-45.0, 45.0, 75.0, 165.0, 195.0, 285.0)
#: Height of the platform's joint plane above the base's at the home pose [m].
HOME_HEIGHT = 0.5
CYLINDER_LENGTH = 0.3  # from the base U joint [m]
PISTON_LENGTH = 0.3  # down from the tip [m]


def circle_point(radius: float, angle_deg: float) -> np.ndarray:
    angle = math.radians(angle_deg)
    return np.array([radius * math.cos(angle), radius * math.sin(angle), 0.0])


def home_legs(r_base: float, r_platform: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(b_i, leg vector a_i + p_0 - b_i) of each leg at the home pose (platform level, joint plane at HOME_HEIGHT)."""
    p0 = np.array([0.0, 0.0, HOME_HEIGHT])
    return [(circle_point(r_base, tb), p0 + circle_point(r_platform, tp) - circle_point(r_base, tb))
            for tb, tp in zip(BASE_ANGLES, PLATFORM_ANGLES, strict=True)]


def mount_rotation(leg: np.ndarray) -> np.ndarray:
    """The leg frame: the smallest rotation taking z to the home leg direction (U at zero along the leg)."""
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), leg / np.linalg.norm(leg)).matrix()


def expected_legs(r_base: float, r_platform: float) -> list[dict]:
    legs = []
    for prefix, (b, leg) in zip(LEGS, home_legs(r_base, r_platform), strict=True):
        rpy = pin.rpy.matrixToRpy(mount_rotation(leg))
        legs.append({"urdf": "leg.urdf", "prefix": prefix, "xyz": [float(x) for x in b],
                     "rpy": [float(x) for x in rpy]})
    # the platform's ball joint sits on leg 1's tip; its frame is the world's at the home pose
    rotation = mount_rotation(home_legs(r_base, r_platform)[0][1]).T
    legs.append({"urdf": "platform.urdf", "prefix": "platform_", "parent": "leg1_piston", "joint": "revolute",
                 "axis": [1.0, 0.0, 0.0], "rpy": [float(x) for x in pin.rpy.matrixToRpy(rotation)]})
    return legs


def check_sidecar(sidecar: dict, r_base: float, r_platform: float) -> None:
    expected = expected_legs(r_base, r_platform)
    for have, want in zip(sidecar["legs"], expected, strict=True):
        for key, value in want.items():
            given = have.get(key, [0.0, 0.0, 0.0] if key in ("xyz", "rpy", "axis") else None)
            same = np.allclose(given, value, atol=1e-12) if key in ("xyz", "rpy", "axis") else given == value
            if not same:
                raise SystemExit(f"legs entry {have.get('prefix')}: {key} must be {value}, got {given}\n"
                                 f"expected legs:\n" + "\n".join(f"  - {e}" for e in expected))
    length = float(np.linalg.norm(home_legs(r_base, r_platform)[0][1]))
    for prefix in LEGS:
        guess = sidecar["initial_guess"].get(f"{prefix}slider")
        if guess is None or abs(guess - length) > 1e-12:
            raise SystemExit(f"initial_guess.{prefix}slider must be the home leg length {length!r}, got {guess}")


def _same(values: dict, names, what: str) -> float:
    numbers = [values[n] for n in names]
    if max(numbers) - min(numbers) > 1e-12:
        raise SystemExit(f"one leg URDF holds one {what}, but the set gives {dict(zip(names, numbers, strict=True))}")
    return numbers[0]


def main() -> list[Path]:
    sidecar = load_yaml_file(HERE / "stewart.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    r_base, r_platform, h_tool = length["r_base"], length["r_platform"], length["h_tool"]
    check_sidecar(sidecar, r_base, r_platform)
    m_cylinder = _same(mass, [p + "cylinder" for p in LEGS], "cylinder mass")
    m_piston = _same(mass, [p + "piston" for p in LEGS], "piston mass")
    z = (0.0, 0.0, 1.0)
    leg = uw.write(
        "stewart_leg",
        [
            uw.body_link("base", sphere=0.015),
            uw.rod_link("cylinder", m_cylinder, (0.0, 0.0, CYLINDER_LENGTH), radius=0.015),
            uw.body_link("cylinder_end"),
            uw.rod_link("piston", m_piston, (0.0, 0.0, 0.0), start=(0.0, 0.0, -PISTON_LENGTH), radius=0.008),
            uw.body_link("piston_foot"),
        ],
        [
            # the universal joint: a placeholder the sidecar converts (universal_xy: u about x, then u_y about y)
            uw.joint("u", "base", "cylinder", axis=(1.0, 0.0, 0.0)),
            uw.joint("cylinder_top", "cylinder", "cylinder_end", xyz=(0.0, 0.0, CYLINDER_LENGTH), kind="fixed"),
            # the actuator: its coordinate is the leg length, U centre to tip (the piston frame's origin)
            uw.joint("slider", "cylinder", "piston", axis=z, kind="prismatic"),
            uw.joint("piston_bottom", "piston", "piston_foot", xyz=(0.0, 0.0, -PISTON_LENGTH), kind="fixed"),
        ],
        HERE / "leg.urdf",
    )
    a1 = circle_point(r_platform, PLATFORM_ANGLES[0])
    platform = uw.write(
        "stewart_platform",
        [
            uw.body_link("attach1"),
            uw.disc_link("plate", mass["platform_plate"], r_platform, thickness=0.02),
            uw.body_link("centre", sphere=0.01),
            *(uw.body_link(f"attach{i}") for i in range(2, 7)),
        ],
        [
            # the ball joint on leg 1's tip is the sidecar's mount joint, converted to spherical (root: attach1)
            # attachment 1 is leg 1's tip, the ball joint's centre; the plate's centre is -a_1 from there
            uw.joint("attach1_plate", "attach1", "plate", xyz=-a1, kind="fixed"),
            uw.joint("plate_centre", "plate", "centre", xyz=(0.0, 0.0, h_tool), kind="fixed"),
            # the other attachments hang on attachment 1, at a_i - a_1: the plate's offset does not move them
            *(uw.joint(f"attach1_attach{i}", "attach1", f"attach{i}", kind="fixed",
                       xyz=circle_point(r_platform, PLATFORM_ANGLES[i - 1]) - a1)
              for i in range(2, 7)),
        ],
        HERE / "platform.urdf",
    )
    return [leg, platform]


if __name__ == "__main__":
    for path in main():
        print(f"wrote {path}")
