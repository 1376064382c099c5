# Clavel's Delta as industrial Deltas are built: three legs at 120 degrees, each an
# actuated shoulder, an upper arm and a spatial parallelogram of two equal forearm
# rods between ball joints. Base above the platform, gravity along -z. The task is
# the position of the platform centre.
#
# One leg URDF (leg.urdf) is mounted three times on the base circle. In each leg's
# frame x points radially outwards, y along the shoulder axis, z up. A leg is: the
# actuated shoulder (axis y), the upper arm along its x, and at the arm's tip two
# ball joints elbow_a and elbow_b, w = 0.06 m apart along y, each carrying a forearm
# rod that ends at a ball centre on the platform (frames tip_a and tip_b). The two
# platform balls of a leg are w apart along the same direction, so each leg's four
# balls form a parallelogram; the three parallelograms keep the platform's
# orientation.
#
# The ball joints are URDF revolute placeholders turned into Pinocchio spherical
# joints (joints:). The platform (platform.urdf) hangs on leg 1's rod a by a ball
# joint, leg1_wrist_a (the platform's mount joint); the five other rods close onto
# the platform's attachment frames with point closures. Every rod spins idly about
# its axis: 24 velocity coordinates, 15 closure rows, mobility 9 = 3 actuators and
# 6 idle spins, one coordinate of each locked by the loader. The rods' inertias
# come from 'rods', so their spins carry no inertia.
#
# The ball placements are oriented so that their neutral configuration (the
# identity) is the default assembly of the nominal set: a forearm's -z axis runs
# along the rod and the platform frames are world aligned (generate.py). The
# platform radius r_platform = 0.05 m and the ball spacing w are design constants
# of generate.py, the same in both sets.
#
# The URDFs are written by generate.py from the 'nominal' set: the design values,
# identical for the three legs. 'actual' is the robot as built: each length a few
# percent off (the two rods of a parallelogram stay equal), each mass about 10 % off.
name: delta_ss
description: Clavel's Delta with spherical-spherical parallelograms, three actuated shoulders, platform position as task.
legs:
  - {urdf: leg.urdf, prefix: leg1_, xyz: [0.2, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - {urdf: leg.urdf, prefix: leg2_, xyz: [-0.1, 0.17320508075688773, 0.0], rpy: [0.0, 0.0, 2.0943951023931953]}
  - {urdf: leg.urdf, prefix: leg3_, xyz: [-0.1, -0.17320508075688773, 0.0], rpy: [0.0, 0.0, -2.0943951023931953]}
  - {urdf: platform.urdf, prefix: platform_, parent: leg1_tip_a, joint: revolute, joint_name: leg1_wrist_a}
joints:
  leg1_elbow_a: spherical
  leg1_elbow_b: spherical
  leg2_elbow_a: spherical
  leg2_elbow_b: spherical
  leg3_elbow_a: spherical
  leg3_elbow_b: spherical
  leg1_wrist_a: spherical
gravity: [0.0, 0.0, -9.81]
actuated: [leg1_shoulder, leg2_shoulder, leg3_shoulder]
closures:
  - {name: P1b, frames: [leg1_tip_b, platform_attach1b], type: point}
  - {name: P2a, frames: [leg2_tip_a, platform_attach2a], type: point}
  - {name: P2b, frames: [leg2_tip_b, platform_attach2b], type: point}
  - {name: P3a, frames: [leg3_tip_a, platform_attach3a], type: point}
  - {name: P3b, frames: [leg3_tip_b, platform_attach3b], type: point}
end_effector:
  frame: platform_centre
  task: [x, y, z]
parameters:
  # upper-arm length of leg i: both elbow balls and the arm's tip frame
  la_1: [{joint: leg1_elbow_a, axis: x}, {joint: leg1_elbow_b, axis: x}, {joint: leg1_upper_arm_tip, axis: x}]
  la_2: [{joint: leg2_elbow_a, axis: x}, {joint: leg2_elbow_b, axis: x}, {joint: leg2_upper_arm_tip, axis: x}]
  la_3: [{joint: leg3_elbow_a, axis: x}, {joint: leg3_elbow_b, axis: x}, {joint: leg3_upper_arm_tip, axis: x}]
  # forearm length of leg i (its two rods are equal: a parallelogram); leg 1's rod a
  # also carries the platform's ball joint
  lf_1:
    - {joint: leg1_forearm_a_tip, axis: z, scale: -1.0}
    - {joint: leg1_forearm_b_tip, axis: z, scale: -1.0}
    - {joint: leg1_wrist_a, axis: z, scale: -1.0}
  lf_2: [{joint: leg2_forearm_a_tip, axis: z, scale: -1.0}, {joint: leg2_forearm_b_tip, axis: z, scale: -1.0}]
  lf_3: [{joint: leg3_forearm_a_tip, axis: z, scale: -1.0}, {joint: leg3_forearm_b_tip, axis: z, scale: -1.0}]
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
rods:
  leg1_upper_arm: [leg1_shoulder, leg1_arm_tip]
  leg1_forearm_a: [leg1_elbow_a, leg1_tip_a]
  leg1_forearm_b: [leg1_elbow_b, leg1_tip_b]
  leg2_upper_arm: [leg2_shoulder, leg2_arm_tip]
  leg2_forearm_a: [leg2_elbow_a, leg2_tip_a]
  leg2_forearm_b: [leg2_elbow_b, leg2_tip_b]
  leg3_upper_arm: [leg3_shoulder, leg3_arm_tip]
  leg3_forearm_a: [leg3_elbow_a, leg3_tip_a]
  leg3_forearm_b: [leg3_elbow_b, leg3_tip_b]
parameter_sets:
  actual:    # as built
    lengths: {la_1: 0.255, la_2: 0.246, la_3: 0.253, lf_1: 0.594, lf_2: 0.609, lf_3: 0.603, r_base: 0.203}
    masses: {leg1_upper_arm: 0.33, leg2_upper_arm: 0.27, leg3_upper_arm: 0.32,
             leg1_forearm_a: 0.088, leg1_forearm_b: 0.073, leg2_forearm_a: 0.085,
             leg2_forearm_b: 0.09, leg3_forearm_a: 0.075, leg3_forearm_b: 0.087, platform_plate: 0.33}
  nominal:   # design values (written into the URDFs)
    lengths: {la_1: 0.25, la_2: 0.25, la_3: 0.25, lf_1: 0.6, lf_2: 0.6, lf_3: 0.6, r_base: 0.2}
    masses: {leg1_upper_arm: 0.3, leg2_upper_arm: 0.3, leg3_upper_arm: 0.3,
             leg1_forearm_a: 0.08, leg1_forearm_b: 0.08, leg2_forearm_a: 0.08,
             leg2_forearm_b: 0.08, leg3_forearm_a: 0.08, leg3_forearm_b: 0.08, platform_plate: 0.3}
urdf_parameter_set: nominal
# Default assembly: the symmetric translational one, upper arms 30 deg below the
# horizontal, platform centre 0.60 m below the base. The balls start at their
# neutral (identity) rotation, which generate.py made this assembly's.
initial_guess:
  leg1_shoulder: 30 deg
  leg2_shoulder: 30 deg
  leg3_shoulder: 30 deg
scenarios:
  default: setpoint
  adaptation: {uncertain: [la_1, la_2, la_3], inertia: rods, nominal: nominal, mass_error: 0.1}
  setpoint:
    reference: {type: setpoint, x: [0.03, 0.02, -0.63]}
    start: {leg1_shoulder: 30 deg, leg2_shoulder: 30 deg, leg3_shoulder: 30 deg}
    duration: 12.0
  circle:
    reference: {type: circle, center: [0.0, 0.0, -0.62], radius: 0.05, omega: 1.0}
    start: reference
    duration: 12.0
