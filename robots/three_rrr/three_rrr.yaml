# A planar 3-RRR: three identical R-R legs at 120 degrees on a base circle, closing
# on a triangular platform. The task is the position and yaw of the platform centre.
#
# One leg URDF (leg.urdf) is mounted three times. Each leg's frame has its x axis
# pointing from its base joint towards the centre of the base circle, so the leg
# angles below are the same for the three legs in the symmetric assembly. The
# platform (platform.urdf) hangs on leg 1's tip through a revolute mount joint:
# that joint is leg 1's third R. Its root frame is vertex 1, its x axis points from
# vertex 1 to the centre. Legs 2 and 3 close on vertices 2 and 3 (planar points: the
# free rotation about z is their third R).
#
# The mechanism moves in the vertical x-y plane (revolute axes along z) with
# gravity along -y. Leg 1 sits on the left (-x), leg 2 lower right, leg 3 upper right.
#
# The URDFs are written by generate.py from the 'nominal' set: the design values,
# identical for the three legs. 'actual' is the robot as built: each length a few
# percent off, each mass about 10 % off.
name: three_rrr
description: Planar 3-RRR, three actuated base joints, platform position and yaw as task.
legs:
  - {urdf: leg.urdf, prefix: leg1_, xyz: [-0.3, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - {urdf: leg.urdf, prefix: leg2_, xyz: [0.15, -0.2598076211353316, 0.0], rpy: [0.0, 0.0, 2.0943951023931953]}
  - {urdf: leg.urdf, prefix: leg3_, xyz: [0.15, 0.2598076211353316, 0.0], rpy: [0.0, 0.0, -2.0943951023931953]}
  - {urdf: platform.urdf, prefix: platform_, parent: leg1_tip, joint: revolute, axis: [0, 0, 1]}
gravity: [0.0, -9.81, 0.0]
actuated: [leg1_active, leg2_active, leg3_active]
closures:
  - {name: C2, frames: [leg2_tip, platform_vertex2], type: planar_point, plane: xy}
  - {name: C3, frames: [leg3_tip, platform_vertex3], type: planar_point, plane: xy}
end_effector:
  frame: platform_centre
  task: [x, y, yaw]
parameters:
  l1_1: {joint: leg1_elbow, axis: x}        # proximal length of leg 1
  l1_2: {joint: leg2_elbow, axis: x}
  l1_3: {joint: leg3_elbow, axis: x}
  # distal lengths; leg 1's tip also carries the platform mount joint
  l2_1: [{joint: leg1_distal_tip, axis: x}, {joint: platform_mount, axis: x}]
  l2_2: {joint: leg2_distal_tip, axis: x}
  l2_3: {joint: leg3_distal_tip, axis: x}
  # base circle radius: each leg's mount frame and active joint (at angles 180, 300, 60 deg)
  r_base:
    - {joint: leg1_mount, axis: x, scale: -1.0}
    - {joint: leg1_active, axis: x, scale: -1.0}
    - {joint: leg2_mount, axis: x, scale: 0.5}
    - {joint: leg2_mount, axis: y, scale: -0.8660254037844386}
    - {joint: leg2_active, axis: x, scale: 0.5}
    - {joint: leg2_active, axis: y, scale: -0.8660254037844386}
    - {joint: leg3_mount, axis: x, scale: 0.5}
    - {joint: leg3_mount, axis: y, scale: 0.8660254037844386}
    - {joint: leg3_active, axis: x, scale: 0.5}
    - {joint: leg3_active, axis: y, scale: 0.8660254037844386}
  # platform circumradius. The first binding moves the plate (and the frames
  # attached to it) from vertex 1; the vertex bindings then set their absolute
  # offsets from vertex 1, so they must come after it.
  r_platform:
    - {joint: platform_vertex1_plate, axis: x}
    - {joint: platform_plate_vertex2, axis: x, scale: 1.5}
    - {joint: platform_plate_vertex2, axis: y, scale: -0.8660254037844386}
    - {joint: platform_plate_vertex3, axis: x, scale: 1.5}
    - {joint: platform_plate_vertex3, axis: y, scale: 0.8660254037844386}
rods:
  leg1_proximal: [leg1_active, leg1_elbow]
  leg1_distal: [leg1_elbow, leg1_tip]
  leg2_proximal: [leg2_active, leg2_elbow]
  leg2_distal: [leg2_elbow, leg2_tip]
  leg3_proximal: [leg3_active, leg3_elbow]
  leg3_distal: [leg3_elbow, leg3_tip]
parameter_sets:
  actual:    # as built
    lengths: {l1_1: 0.184, l1_2: 0.176, l1_3: 0.182, l2_1: 0.177, l2_2: 0.185, l2_3: 0.181,
              r_base: 0.303, r_platform: 0.102}
    masses: {leg1_proximal: 0.22, leg2_proximal: 0.18, leg3_proximal: 0.21,
             leg1_distal: 0.165, leg2_distal: 0.135, leg3_distal: 0.16, platform_plate: 0.33}
  nominal:   # design values (written into the URDFs)
    lengths: {l1_1: 0.18, l1_2: 0.18, l1_3: 0.18, l2_1: 0.18, l2_2: 0.18, l2_3: 0.18,
              r_base: 0.3, r_platform: 0.1}
    masses: {leg1_proximal: 0.2, leg2_proximal: 0.2, leg3_proximal: 0.2,
             leg1_distal: 0.15, leg2_distal: 0.15, leg3_distal: 0.15, platform_plate: 0.3}
urdf_parameter_set: nominal
# Default assembly: the symmetric one, every elbow on the same side (counter-clockwise
# of the line from its base joint to the centre), platform near the centre, yaw ~0.
initial_guess:
  leg1_active: 56.25 deg
  leg1_elbow: -112.5 deg
  leg2_active: 56.25 deg
  leg2_elbow: -112.5 deg
  leg3_active: 56.25 deg
  leg3_elbow: -112.5 deg
  platform_mount: 56.25 deg
# Default scenario: a set point 2 and 3 cm from the default platform centre and
# 3 degrees of yaw (0.05 rad) away, reached from the default configuration at rest.
# The controllers adapt the three proximal lengths; their model is the nominal set
# with every mass 10 % heavier. The paper's gains (beta1 = beta2 = k1 = k2 = 1)
# suit this robot: backstepping stays below 1 mm (and 1 mrad) from t = 3.5 s on.
scenarios:
  default: setpoint
  adaptation: {uncertain: [l1_1, l1_2, l1_3], inertia: rods, nominal: nominal, mass_error: 0.1}
  setpoint:
    reference: {type: setpoint, x: [0.02, 0.03, 0.05]}
    start: {leg1_active: 56.25 deg, leg2_active: 56.25 deg, leg3_active: 56.25 deg}
    duration: 12.0
