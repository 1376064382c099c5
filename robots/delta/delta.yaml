# A translational Delta-like robot: three R-U-U legs at 120 degrees, base above the
# platform, gravity along -z. The task is the position of the platform centre.
#
# One leg URDF (leg.urdf) is mounted three times on the base circle. In each leg's
# frame x points radially outwards, y along the shoulder axis, z up. A leg is: the
# actuated shoulder (axis y), the upper arm, the elbow U (elbow_1 about y, a small
# cross, elbow_2 about x), the forearm hanging along its -z, the wrist U (wrist_1
# about x, a small cross, wrist_2 about y) and a small terminal body 'end'. The
# shoulder, elbow_1 and wrist_2 axes are parallel, and so are elbow_2 and wrist_1:
# this is what keeps the platform translational.
#
# The platform (platform.urdf) is fixed to leg 1's terminal body; its root frame is
# attachment 1 (leg 1's wrist centre, axes as leg 1's), its centre is r_platform
# inwards from there. The terminal bodies of legs 2 and 3 are welded to the
# attachment frames 2 and 3, which carry the orientation of their leg's frame.
# Mobility 3: 15 joints, 12 closure rows.
#
# R-U-U legs also assemble in modes where the platform rotates. The default
# assembly is the translational one: from a symmetric guess where each wrist U
# undoes its elbow rotation (wrist_1 = -elbow_2, wrist_2 = -(shoulder + elbow_1)),
# the platform orientation is the identity and stays so under forward kinematics.
#
# The URDFs are written by generate.py from the 'nominal' set: the design values,
# identical for the three legs. 'actual' is the robot as built: each length a few
# percent off, the arm and platform masses about 10 % off (the small U crosses and
# terminal bodies keep their URDF masses in both sets).
name: delta
description: Translational Delta, three R-U-U legs, three actuated shoulders, platform position as task.
legs:
  - {urdf: leg.urdf, prefix: leg1_, xyz: [0.2, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - {urdf: leg.urdf, prefix: leg2_, xyz: [-0.1, 0.17320508075688773, 0.0], rpy: [0.0, 0.0, 2.0943951023931953]}
  - {urdf: leg.urdf, prefix: leg3_, xyz: [-0.1, -0.17320508075688773, 0.0], rpy: [0.0, 0.0, -2.0943951023931953]}
  - {urdf: platform.urdf, prefix: platform_, parent: leg1_end, joint: fixed}
gravity: [0.0, 0.0, -9.81]
actuated: [leg1_shoulder, leg2_shoulder, leg3_shoulder]
closures:
  - {name: W2, frames: [leg2_end, platform_attach2], type: weld}
  - {name: W3, frames: [leg3_end, platform_attach3], type: weld}
end_effector:
  frame: platform_centre
  task: [x, y, z]
parameters:
  la_1: {joint: leg1_elbow_1, axis: x}             # upper-arm length of leg 1
  la_2: {joint: leg2_elbow_1, axis: x}
  la_3: {joint: leg3_elbow_1, axis: x}
  lf_1: {joint: leg1_wrist_1, axis: z, scale: -1.0}  # forearm length of leg 1
  lf_2: {joint: leg2_wrist_1, axis: z, scale: -1.0}
  lf_3: {joint: leg3_wrist_1, axis: z, scale: -1.0}
  # base circle radius: each leg's mount frame and shoulder joint (at angles 0, 120, 240 deg)
  r_base:
    - {joint: leg1_mount, axis: x}
    - {joint: leg1_shoulder, axis: x}
    - {joint: leg2_mount, axis: x, scale: -0.5}
    - {joint: leg2_mount, axis: y, scale: 0.8660254037844386}
    - {joint: leg2_shoulder, axis: x, scale: -0.5}
    - {joint: leg2_shoulder, axis: y, scale: 0.8660254037844386}
    - {joint: leg3_mount, axis: x, scale: -0.5}
    - {joint: leg3_mount, axis: y, scale: -0.8660254037844386}
    - {joint: leg3_shoulder, axis: x, scale: -0.5}
    - {joint: leg3_shoulder, axis: y, scale: -0.8660254037844386}
  # platform radius (centre to each wrist centre). The first binding moves the plate
  # (and the frames attached to it) from attachment 1; the next ones then set the
  # absolute offsets of attachments 2 and 3 from attachment 1, so they come after it.
  r_platform:
    - {joint: platform_attach1_plate, axis: x, scale: -1.0}
    - {joint: platform_plate_attach2, axis: x, scale: -1.5}
    - {joint: platform_plate_attach2, axis: y, scale: 0.8660254037844386}
    - {joint: platform_plate_attach3, axis: x, scale: -1.5}
    - {joint: platform_plate_attach3, axis: y, scale: -0.8660254037844386}
rods:
  leg1_upper_arm: [leg1_shoulder, leg1_elbow_1]
  leg1_forearm: [leg1_elbow_2, leg1_wrist_1]
  leg2_upper_arm: [leg2_shoulder, leg2_elbow_1]
  leg2_forearm: [leg2_elbow_2, leg2_wrist_1]
  leg3_upper_arm: [leg3_shoulder, leg3_elbow_1]
  leg3_forearm: [leg3_elbow_2, leg3_wrist_1]
parameter_sets:
  actual:    # as built
    lengths: {la_1: 0.204, la_2: 0.197, la_3: 0.203, lf_1: 0.446, lf_2: 0.455, lf_3: 0.452,
              r_base: 0.202, r_platform: 0.0505}
    masses: {leg1_upper_arm: 0.38, leg2_upper_arm: 0.32, leg3_upper_arm: 0.37,
             leg1_forearm: 0.165, leg2_forearm: 0.135, leg3_forearm: 0.16, platform_plate: 0.44}
  nominal:   # design values (written into the URDFs)
    lengths: {la_1: 0.2, la_2: 0.2, la_3: 0.2, lf_1: 0.45, lf_2: 0.45, lf_3: 0.45,
              r_base: 0.2, r_platform: 0.05}
    masses: {leg1_upper_arm: 0.35, leg2_upper_arm: 0.35, leg3_upper_arm: 0.35,
             leg1_forearm: 0.15, leg2_forearm: 0.15, leg3_forearm: 0.15, platform_plate: 0.4}
urdf_parameter_set: nominal
# Default assembly: the symmetric translational one, upper arms 30 deg below the
# horizontal, platform centre about 0.41 m below the base.
initial_guess:
  leg1_shoulder: 30 deg
  leg1_elbow_1: 16 deg
  leg1_elbow_2: 0.0
  leg1_wrist_1: 0.0
  leg1_wrist_2: -46 deg
  leg2_shoulder: 30 deg
  leg2_elbow_1: 16 deg
  leg2_elbow_2: 0.0
  leg2_wrist_1: 0.0
  leg2_wrist_2: -46 deg
  leg3_shoulder: 30 deg
  leg3_elbow_1: 16 deg
  leg3_elbow_2: 0.0
  leg3_wrist_1: 0.0
  leg3_wrist_2: -46 deg
# Default scenario: a set point 2-3 cm from the default platform centre in each
# direction, reached from the default configuration at rest. The controllers adapt
# the three upper-arm lengths; their model is the nominal set with every mass 10 %
# heavier. The paper's gains (beta1 = beta2 = k1 = k2 = 1) suit this robot:
# backstepping stays below 1 mm from t = 3.6 s on.
scenarios:
  default: setpoint
  adaptation: {uncertain: [la_1, la_2, la_3], inertia: rods, nominal: nominal, mass_error: 0.1}
  setpoint:
    reference: {type: setpoint, x: [0.03, 0.02, -0.44]}
    start: {leg1_shoulder: 30 deg, leg2_shoulder: 30 deg, leg3_shoulder: 30 deg}
    duration: 12.0
