"""Write leg.urdf and platform.urdf of the 3-RRR from the sidecar's URDF parameter set.

The three legs share one URDF, so the set written into it (``nominal``, the design)
must give the three legs the same lengths and masses; the script also checks that
the leg placements of the sidecar lie on the base circle of that set.
Run ``python robots/three_rrr/generate.py`` after changing the sidecar's values.
"""

import math
from pathlib import Path

import numpy as np
import yourdfpy

from parallel_adaptive.description import urdf_writer as uw
from parallel_adaptive.description.yaml_loader import load_yaml_file

HERE = Path(__file__).resolve().parent
LEGS = ("leg1_", "leg2_", "leg3_")
LEG_ANGLES = (math.pi, 5.0 * math.pi / 3.0, math.pi / 3.0)  # base joints on the base circle [rad]


def _same(values: dict, names, what: str) -> float:
    numbers = [values[n] for n in names]
    if max(numbers) - min(numbers) > 1e-12:
        raise SystemExit(f"one leg URDF holds one {what}, but the set gives {dict(zip(names, numbers, strict=True))}")
    return numbers[0]


def plate_link(name: str, mass: float, radius: float, thickness: float = 0.006) -> yourdfpy.Link:
    """A uniform equilateral triangle of circumradius ``radius`` [m], centred on the link frame."""
    izz = mass * radius**2 / 4.0  # side a = sqrt(3) r, polar moment m a^2 / 12
    inertia = np.diag([izz / 2.0, izz / 2.0, izz])
    visual = yourdfpy.Visual(
        name=f"{name}_visual",
        origin=uw.transform(),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=thickness)),
        material=yourdfpy.Material(name="link"),
    )
    return yourdfpy.Link(
        name=name, inertial=yourdfpy.Inertial(origin=uw.transform(), mass=mass, inertia=inertia), visuals=[visual]
    )


def check_legs(sidecar: dict, r_base: float) -> None:
    for leg, angle in zip(sidecar["legs"][:3], LEG_ANGLES, strict=True):
        xyz = np.array([r_base * math.cos(angle), r_base * math.sin(angle), 0.0])
        rpy = np.array([0.0, 0.0, math.remainder(angle + math.pi, 2.0 * math.pi)])
        if not (np.allclose(leg["xyz"], xyz, atol=1e-12) and np.allclose(leg["rpy"], rpy, atol=1e-12)):
            raise SystemExit(f"{leg['prefix']} must be mounted at xyz {list(xyz)} rpy {list(rpy)}")


def main() -> list[Path]:
    sidecar = load_yaml_file(HERE / "three_rrr.yaml")
    values = sidecar["parameter_sets"][sidecar["urdf_parameter_set"]]
    length, mass = values["lengths"], values["masses"]
    l1 = _same(length, [f"l1_{i}" for i in (1, 2, 3)], "proximal length")
    l2 = _same(length, [f"l2_{i}" for i in (1, 2, 3)], "distal length")
    m1 = _same(mass, [p + "proximal" for p in LEGS], "proximal mass")
    m2 = _same(mass, [p + "distal" for p in LEGS], "distal mass")
    check_legs(sidecar, length["r_base"])
    leg = uw.write(
        "three_rrr_leg",
        [
            uw.body_link("base", sphere=0.01),
            uw.rod_link("proximal", m1, (l1, 0.0, 0.0)),
            uw.rod_link("distal", m2, (l2, 0.0, 0.0)),
            uw.body_link("tip", sphere=0.006),
        ],
        [
            uw.joint("active", "base", "proximal"),
            uw.joint("elbow", "proximal", "distal", xyz=(l1, 0.0, 0.0)),
            uw.joint("distal_tip", "distal", "tip", xyz=(l2, 0.0, 0.0), kind="fixed"),
        ],
        HERE / "leg.urdf",
    )
    rp = length["r_platform"]
    s = math.sqrt(3.0) / 2.0
    platform = uw.write(
        "three_rrr_platform",
        [
            uw.body_link("vertex1", sphere=0.006),
            plate_link("plate", mass["platform_plate"], rp),
            uw.body_link("centre"),
            uw.body_link("vertex2", sphere=0.006),
            uw.body_link("vertex3", sphere=0.006),
        ],
        [
            uw.joint("vertex1_plate", "vertex1", "plate", xyz=(rp, 0.0, 0.0), kind="fixed"),
            uw.joint("plate_centre", "plate", "centre", kind="fixed"),
            # offsets from vertex 1 (the frame of the mount joint), see the sidecar's r_platform
            uw.joint("plate_vertex2", "plate", "vertex2", xyz=(0.5 * rp, -s * rp, 0.0), kind="fixed"),
            uw.joint("plate_vertex3", "plate", "vertex3", xyz=(0.5 * rp, s * rp, 0.0), kind="fixed"),
        ],
        HERE / "platform.urdf",
    )
    return [leg, platform]


if __name__ == "__main__":
    for path in main():
        print(f"wrote {path}")
