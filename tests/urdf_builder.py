"""Small URDF texts for the mechanism tests, written from a list of joints.

Each link is a uniform slender rod from its joint's origin to a given end point (or a
small sphere); ``<limit>`` tags carry effort and velocity only, as the URDF
specification lets lower and upper default to 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class J:
    """A joint and the link it carries."""

    name: str
    kind: str  # revolute, prismatic, continuous, fixed
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    rod: tuple | None = None  # the child link's rod end in its frame (None: a 10 g sphere)
    mass: float = 0.2


def _inertial(rod: tuple | None, mass: float) -> str:
    if rod is None:
        i = 0.4 * mass * 0.01**2
        return (f'<inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
                f'<inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>')
    end = np.array(rod, dtype=float)
    length = np.linalg.norm(end)
    u = end / length
    inertia = mass * length**2 / 12.0 * (np.eye(3) - np.outer(u, u))
    c = 0.5 * end
    return (f'<inertial><origin xyz="{c[0]} {c[1]} {c[2]}"/><mass value="{mass}"/>'
            f'<inertia ixx="{inertia[0, 0]}" ixy="{inertia[0, 1]}" ixz="{inertia[0, 2]}" iyy="{inertia[1, 1]}" '
            f'iyz="{inertia[1, 2]}" izz="{inertia[2, 2]}"/></inertial>')


def urdf(name: str, joints: list[J], frames: dict[str, tuple[str, tuple]] | None = None) -> str:
    """The URDF text: a ``base`` link, the joints and links, and ``frames`` as fixed joints to massless links.

    ``frames`` maps a frame name to (parent link, xyz).
    """
    parts = [f'<robot name="{name}">', '<link name="base"/>']
    for j in joints:
        parts.append(f'<link name="{j.child}">{_inertial(j.rod, j.mass)}</link>')
        limit = '<limit effort="10" velocity="10"/>' if j.kind in ("revolute", "prismatic") else ""
        axis = f'<axis xyz="{j.axis[0]} {j.axis[1]} {j.axis[2]}"/>' if j.kind != "fixed" else ""
        parts.append(
            f'<joint name="{j.name}" type="{j.kind}"><parent link="{j.parent}"/><child link="{j.child}"/>'
            f'<origin xyz="{j.xyz[0]} {j.xyz[1]} {j.xyz[2]}" rpy="{j.rpy[0]} {j.rpy[1]} {j.rpy[2]}"/>'
            f'{axis}{limit}</joint>'
        )
    for frame, (parent, xyz) in (frames or {}).items():
        parts.append(f'<link name="{frame}"/>')
        parts.append(f'<joint name="{frame}_joint" type="fixed"><parent link="{parent}"/><child link="{frame}"/>'
                     f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


# -- the mechanisms -----------------------------------------------------------------
#: RSSR spatial four-bar: crank about z at the origin, a rod from the crank's tip
#: (a ball joint) to the tip of a rocker about y at (D, 0, H). The rod's spin about
#: the line through its two ball centres is idle.
CRANK, ROD, ROCKER, D, H = 0.1, 0.3, 0.2, 0.25, 0.1


def rssr(ball: str = "revolute", pendulum: bool = False) -> str:
    """The RSSR's URDF; the joint ``ball`` (a URDF revolute) is to be converted by the sidecar.

    ``pendulum`` hangs a rod from the crank's tip by a revolute joint, in no loop.
    """
    joints = [
        J("crank", "revolute", "base", "crank_link", rod=(CRANK, 0, 0)),
        J("ball", ball, "crank_link", "rod", xyz=(CRANK, 0, 0), rod=(ROD, 0, 0)),
        J("mount", "revolute", "base", "mount_link", xyz=(D, 0, H), axis=(0, 0, 1)),
        J("rocker", "revolute", "mount_link", "rocker_link", axis=(0, 1, 0), rod=(ROCKER, 0, 0)),
    ]
    if pendulum:
        joints.append(J("pendulum", "revolute", "crank_link", "pendulum_link", xyz=(CRANK, 0, 0), axis=(1, 0, 0),
                        rod=(0, 0, -0.1)))
    return urdf("rssr", joints, frames={"rod_end": ("rod", (ROD, 0, 0)), "rocker_end": ("rocker_link", (ROCKER, 0, 0))})


#: Planar five-bar in the example-parallel-robots style: each leg's last link carries a
#: revolute joint whose frame is welded (6d) to the other's; the welded pair turning
#: together about their common axis is idle. The zero pose is near an assembly (elbows
#: out), as a CAD export's would be.
L1, L2, BASE = 0.2, 0.25, 0.15


def welded_five_bar() -> str:
    """The five-bar's URDF (legs in the x-y plane, joints about z)."""
    return urdf("welded_five_bar", [
        J("mot1", "revolute", "base", "leg1_1", xyz=(-BASE, 0, 0), rpy=(0, 0, 1.75), rod=(L1, 0, 0)),
        J("free1", "revolute", "leg1_1", "leg1_2", xyz=(L1, 0, 0), rpy=(0, 0, -1.2), rod=(L2, 0, 0)),
        J("closedloop1_A", "revolute", "leg1_2", "leg1_3", xyz=(L2, 0, 0), mass=0.01),
        J("mot2", "revolute", "base", "leg2_1", xyz=(BASE, 0, 0), rpy=(0, 0, 1.05), rod=(L1, 0, 0)),
        J("free2", "revolute", "leg2_1", "leg2_2", xyz=(L1, 0, 0), rpy=(0, 0, 1.05), rod=(L2, 0, 0)),
        J("closedloop1_B", "revolute", "leg2_2", "leg2_3", xyz=(L2, 0, 0), mass=0.01),
    ])


def ancestor_four_bar(cut: str) -> str:
    """A four-bar on a moving base link, its loop cut in one of two places.

    Link ``ground`` turns about z at the origin (joint ``swing``); on it, the crank
    (joint ``crank`` at x = 0.5) and the rocker pivot at x = 0.2 of the ground. With
    ``cut="ancestor"`` the chain runs crank → coupler → rocker and closes onto the
    ground itself; with ``cut="branches"`` the rocker hangs from the ground and the
    loop closes between the coupler's and the rocker's tips.
    """
    joints = [
        J("swing", "revolute", "base", "ground", rod=(0.6, 0, 0)),
        J("crank", "revolute", "ground", "crank_link", xyz=(0.5, 0, 0), rod=(0.15, 0, 0)),
        J("coupler", "revolute", "crank_link", "coupler_link", xyz=(0.15, 0, 0), rod=(0.35, 0, 0)),
    ]
    if cut == "ancestor":
        joints.append(J("rocker", "revolute", "coupler_link", "rocker_link", xyz=(0.35, 0, 0), rod=(0.25, 0, 0)))
        frames = {"loop_a": ("rocker_link", (0.25, 0, 0)), "loop_b": ("ground", (0.2, 0, 0)),
                  "tool": ("coupler_link", (0.35, 0, 0))}
    else:
        joints.append(J("rocker", "revolute", "ground", "rocker_link", xyz=(0.2, 0, 0), rod=(0.25, 0, 0)))
        frames = {"loop_a": ("coupler_link", (0.35, 0, 0)), "loop_b": ("rocker_link", (0.25, 0, 0)),
                  "tool": ("coupler_link", (0.35, 0, 0))}
    return urdf(f"four_bar_{cut}", joints, frames)
