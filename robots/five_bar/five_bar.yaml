# The planar five-bar of Zou & Schueller (Robotica), Fig. 1 and Section 4.1.
#
# Joints A and E are actuated and fixed to the base; B and D are passive elbows;
# C is the end-effector where the two distal links meet. Angles of A and E are the
# absolute link angles from +x. The mechanism moves in the vertical x-y plane with
# gravity along -y. The URDF is written by generate.py from the 'actual' set below.
name: five_bar
description: Planar five-bar linkage (paper Fig. 1), two actuated base joints A and E.
urdf: five_bar.urdf
urdf_parameter_set: actual
gravity: [0.0, -9.81, 0.0]
actuated: [A, E]
closures:
  - name: C
    frames: [C, C_right]
    type: planar_point
    plane: xy
end_effector:
  frame: C
  task: [x, y]
parameters:
  l11: {joint: B, axis: x}          # |AB|
  l12: {joint: C_tip, axis: x}      # |BC|
  l21: {joint: D, axis: x}          # |ED|
  l22: {joint: C_right_tip, axis: x}  # |DC|
  l0: {joint: E, axis: x, scale: 2.0}  # |AE| = 2 l0
rods:
  AB: [A, B]
  BC: [B, C]
  DE: [E, D]
  CD: [D, C_right]
parameter_sets:
  actual:   # paper (a)
    lengths: {l11: 0.18, l12: 0.19, l22: 0.20, l21: 0.21, l0: 0.105}
    masses: {AB: 0.21, BC: 0.19, CD: 0.21, DE: 0.20}
  nominal:  # paper (b): the controller's initial estimates
    lengths: {l11: 0.2, l12: 0.2, l22: 0.2, l21: 0.2, l0: 0.1}
    masses: {AB: 0.2, BC: 0.2, CD: 0.2, DE: 0.2}
# Default assembly mode: both elbows outward (B left of line AC, D right of line EC).
initial_guess: {A: 100 deg, B: -70 deg, E: 60 deg, D: 60 deg}
# The paper's two scenarios (Section 4.2). The paper prints the circle with centre
# y = 0, on the base line; it is moved to y = 0.25 m, inside the workspace.
scenarios:
  default: setpoint
  adaptation: {uncertain: [l11, l21], inertia: rods, nominal: nominal}
  setpoint:
    reference: {type: setpoint, x: [0.1, 0.28]}
    start: {A: 100 deg, E: 60 deg}
    duration: 20.0
  circle:
    reference: {type: circle, center: [0.10, 0.25], radius: 0.05, omega: 1.0}
    start: reference
    duration: 20.0
