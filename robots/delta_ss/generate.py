"""Write leg.urdf and platform.urdf of the spherical-spherical Delta from the sidecar.

The three legs share one URDF, so the set written into it (``nominal``, the design)
must give the three legs the same lengths and masses; the script also checks that
the leg placements of the sidecar lie on the base circle of that set.

The ball joints are URDF revolute placeholders that the sidecar turns into
spherical joints. Their placements are oriented so that the neutral configuration
of every ball (the identity rotation) is the default assembly of that set: each
forearm's frame has its -z axis along the rod, and the platform's frames are world
aligned. Newton's method then starts from an assembled configuration in the
translational mode. Run ``python robots/delta_ss/generate.py`` after changing the
sidecar's values.
"""

import math
from pathlib import Path

import numpy as np

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.values import parse_angle
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent
LEGS = ("leg1_", "leg2_", "leg3_")
LEG_ANGLES = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)  # shoulders on the base circle [rad]
#: Design constants, the same in every parameter set [m].
R_PLATFORM = 0.05  # platform centre to the middle of each pair of platform balls
WIDTH = 0.06  # distance between the two balls of a pair (arm tip and platform)
RADIUS = {"arm": 0.012, "rod": 0.005, "ball": 0.008}  # drawn only


def _same(values: dict, names, what: str) -> float:
    numbers = [values[n] for n in names]
    if max(numbers) - min(numbers) > 1e-12:
        raise SystemExit(f"one leg URDF holds one {what}, but the set gives {dict(zip(names, numbers, strict=True))}")
    return numbers[0]


def rod_angle(r_base: float, la: float, lf: float, shoulder: float) -> float:
    """The forearms' angle φ from the vertical in the symmetric assembly (about the shoulder axis y).

    In a leg's frame (x radial outwards, y along the shoulder axis, z up) the elbow is
    at ``(la cos θ, ·, −la sin θ)`` from the shoulder and the platform ball at
    ``(R_PLATFORM − r_base, ·, z)``: the rod spans ``d = (R_PLATFORM − r_base − la cos θ, 0, −h)``
    with ``h`` from ``|d| = lf``; ``R_y(φ)`` takes ``−z`` to ``d/lf``.
    """
    dx = R_PLATFORM - r_base - la * math.cos(shoulder)
    if abs(dx) >= lf:
        raise SystemExit(f"the forearms ({lf} m) cannot reach the platform: horizontal gap {abs(dx)} m")
    dz = -math.sqrt(lf**2 - dx**2)
    return math.atan2(-dx, -dz)


def main() -> list[Path]:
    sidecar = load_yaml_file(HERE / "delta_ss.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    la = _same(length, [f"la_{i}" for i in (1, 2, 3)], "upper-arm length")
    lf = _same(length, [f"lf_{i}" for i in (1, 2, 3)], "forearm length")
    m_arm = _same(mass, [p + "upper_arm" for p in LEGS], "upper-arm mass")
    m_fore = _same(mass, [p + f"forearm_{s}" for p in LEGS for s in "ab"], "forearm mass")
    shoulder = _same({p: parse_angle(sidecar["initial_guess"][p + "shoulder"], HERE, "initial_guess")
                      for p in LEGS}, LEGS, "default shoulder angle")
    uw.check_leg_mounts(sidecar["legs"][:3], length["r_base"], LEG_ANGLES)
    phi = rod_angle(length["r_base"], la, lf, shoulder)
    half = 0.5 * WIDTH
    y = (0.0, 1.0, 0.0)
    leg = uw.write(
        "delta_ss_leg",
        [
            uw.body_link("base", sphere=0.015),
            uw.rod_link("upper_arm", m_arm, (la, 0.0, 0.0), radius=RADIUS["arm"]),
            uw.body_link("arm_tip"),
            uw.rod_link("forearm_a", m_fore, (0.0, 0.0, -lf), radius=RADIUS["rod"]),
            uw.rod_link("forearm_b", m_fore, (0.0, 0.0, -lf), radius=RADIUS["rod"]),
            uw.body_link("tip_a", sphere=RADIUS["ball"]),
            uw.body_link("tip_b", sphere=RADIUS["ball"]),
        ],
        [
            uw.joint("shoulder", "base", "upper_arm", axis=y),
            uw.joint("upper_arm_tip", "upper_arm", "arm_tip", xyz=(la, 0.0, 0.0), kind="fixed"),
            # the elbow balls (revolute placeholders): the forearm frames turned by φ − θ from the arm's
            uw.joint("elbow_a", "upper_arm", "forearm_a", xyz=(la, half, 0.0), rpy=(0.0, phi - shoulder, 0.0)),
            uw.joint("elbow_b", "upper_arm", "forearm_b", xyz=(la, -half, 0.0), rpy=(0.0, phi - shoulder, 0.0)),
            uw.joint("forearm_a_tip", "forearm_a", "tip_a", xyz=(0.0, 0.0, -lf), kind="fixed"),
            uw.joint("forearm_b_tip", "forearm_b", "tip_b", xyz=(0.0, 0.0, -lf), kind="fixed"),
        ],
        HERE / "leg.urdf",
    )
    # the platform hangs on leg 1's ball a (the mount joint, at that rod's tip, axes as the
    # forearm's): its root frame is that ball's centre, turned by φ about y from the world
    turn = np.array([[math.cos(phi), 0.0, math.sin(phi)], [0.0, 1.0, 0.0], [-math.sin(phi), 0.0, math.cos(phi)]])
    centre = turn.T @ np.array([-R_PLATFORM, -half, 0.0])
    links = [uw.body_link("root"), uw.disc_link("plate", mass["platform_plate"], R_PLATFORM + half),
             uw.body_link("centre", sphere=0.008)]
    joints = [uw.joint("root_plate", "root", "plate", xyz=centre, rpy=(0.0, -phi, 0.0), kind="fixed"),
              uw.joint("plate_centre", "plate", "centre", kind="fixed")]
    for index, angle in enumerate(LEG_ANGLES, start=1):
        radial = np.array([math.cos(angle), math.sin(angle), 0.0])
        tangent = np.array([-math.sin(angle), math.cos(angle), 0.0])
        for side, sign in (("a", 1.0), ("b", -1.0)):
            name = f"attach{index}{side}"
            links.append(uw.body_link(name, sphere=RADIUS["ball"]))
            joints.append(uw.joint(f"plate_{name}", "plate", name, xyz=R_PLATFORM * radial + sign * half * tangent,
                                   kind="fixed"))
    platform = uw.write("delta_ss_platform", links, joints, HERE / "platform.urdf")
    return [leg, platform]


if __name__ == "__main__":
    for path in main():
        print(f"wrote {path}")
