"""Write leg.urdf and platform.urdf of the Delta from the sidecar's URDF parameter set.

The three legs share one URDF, so the set written into it (``nominal``, the design)
must give the three legs the same lengths and masses; the script also checks that
the leg placements of the sidecar lie on the base circle of that set.
Run ``python robots/delta/generate.py`` after changing the sidecar's values.
"""

import math
from pathlib import Path

import numpy as np
import yourdfpy

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent
LEGS = ("leg1_", "leg2_", "leg3_")
LEG_ANGLES = (0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0)  # shoulders on the base circle [rad]
CROSS_MASS = 0.02  # U-joint crosses and terminal bodies [kg]
CROSS_RADIUS = 0.012  # they are modelled as small solid spheres [m]


def _same(values: dict, names, what: str) -> float:
    numbers = [values[n] for n in names]
    if max(numbers) - min(numbers) > 1e-12:
        raise SystemExit(f"one leg URDF holds one {what}, but the set gives {dict(zip(names, numbers, strict=True))}")
    return numbers[0]


def small_body(name: str) -> yourdfpy.Link:
    inertia = 0.4 * CROSS_MASS * CROSS_RADIUS**2 * np.eye(3)
    return uw.body_link(name, CROSS_MASS, inertia=inertia, sphere=CROSS_RADIUS)


def main() -> list[Path]:
    sidecar = load_yaml_file(HERE / "delta.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    la = _same(length, [f"la_{i}" for i in (1, 2, 3)], "upper-arm length")
    lf = _same(length, [f"lf_{i}" for i in (1, 2, 3)], "forearm length")
    m_arm = _same(mass, [p + "upper_arm" for p in LEGS], "upper-arm mass")
    m_fore = _same(mass, [p + "forearm" for p in LEGS], "forearm mass")
    uw.check_leg_mounts(sidecar["legs"][:3], length["r_base"], LEG_ANGLES)
    x, y = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    leg = uw.write(
        "delta_leg",
        [
            uw.body_link("base", sphere=0.015),
            uw.rod_link("upper_arm", m_arm, (la, 0.0, 0.0), radius=0.01),
            small_body("elbow_cross"),
            uw.rod_link("forearm", m_fore, (0.0, 0.0, -lf), radius=0.006),
            small_body("wrist_cross"),
            small_body("end"),
        ],
        [
            uw.joint("shoulder", "base", "upper_arm", axis=y),
            uw.joint("elbow_1", "upper_arm", "elbow_cross", xyz=(la, 0.0, 0.0), axis=y),
            uw.joint("elbow_2", "elbow_cross", "forearm", axis=x),
            uw.joint("wrist_1", "forearm", "wrist_cross", xyz=(0.0, 0.0, -lf), axis=x),
            uw.joint("wrist_2", "wrist_cross", "end", axis=y),
        ],
        HERE / "leg.urdf",
    )
    rp = length["r_platform"]
    platform = uw.write(
        "delta_platform",
        [
            uw.body_link("attach1"),
            uw.disc_link("plate", mass["platform_plate"], rp),
            uw.body_link("centre", sphere=0.008),
            uw.body_link("attach2"),
            uw.body_link("attach3"),
        ],
        [
            # attachment 1 is leg 1's wrist centre: the centre is r_platform inwards (-x)
            uw.joint("attach1_plate", "attach1", "plate", xyz=(-rp, 0.0, 0.0), kind="fixed"),
            uw.joint("plate_centre", "plate", "centre", kind="fixed"),
            *(
                uw.joint(f"plate_attach{i}", "plate", f"attach{i}", kind="fixed",
                         xyz=(rp * math.cos(angle), rp * math.sin(angle), 0.0), rpy=(0.0, 0.0, angle))
                for i, angle in ((2, LEG_ANGLES[1]), (3, LEG_ANGLES[2]))
            ),
        ],
        HERE / "platform.urdf",
    )
    return [leg, platform]


if __name__ == "__main__":
    for path in main():
        print(f"wrote {path}")
