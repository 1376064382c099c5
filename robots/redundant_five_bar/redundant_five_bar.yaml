# A redundantly actuated planar mechanism: the paper's five-bar (legs A-B-C and
# E-D-C) with a third actuated leg F-G-C hung from above. The point C has two
# degrees of freedom and three actuators: A and E drive its coordinates, and F,
# whose angle the closures determine, adds torque. The controllers distribute
# their generalized force over the three by minimum norm (docs/redundancy.md).
# Angles of A, E and F are absolute link angles from +x; gravity is along -y.
# The URDF is written by generate.py from the 'actual' set below.
name: redundant_five_bar
description: Planar five-bar with a third actuated leg; 2 DOF, 3 actuators (redundant actuation).
urdf: redundant_five_bar.urdf
urdf_parameter_set: actual
gravity: [0.0, -9.81, 0.0]
actuated: [A, E, F]
redundant: [F]
closures:
  - name: C
    frames: [C, C_right]
    type: planar_point
    plane: xy
  - name: C_top
    frames: [C, C_top]
    type: planar_point
    plane: xy
end_effector:
  frame: C
  task: [x, y]
parameters:
  l11: {joint: B, axis: x}            # |AB|
  l12: {joint: C_tip, axis: x}        # |BC|
  l21: {joint: D, axis: x}            # |ED|
  l22: {joint: C_right_tip, axis: x}  # |DC|
  l31: {joint: G, axis: x}            # |FG|
  l32: {joint: C_top_tip, axis: x}    # |GC|
  l0:                                 # |AE| = 2 l0; F is at (l0, 0.5)
    - {joint: E, axis: x, scale: 2.0}
    - {joint: F, axis: x}
rods:
  AB: [A, B]
  BC: [B, C]
  DE: [E, D]
  CD: [D, C_right]
  FG: [F, G]
  GC: [G, C_top]
parameter_sets:
  actual:
    lengths: {l11: 0.18, l12: 0.19, l22: 0.20, l21: 0.21, l31: 0.19, l32: 0.21, l0: 0.105}
    masses: {AB: 0.21, BC: 0.19, CD: 0.21, DE: 0.20, FG: 0.19, GC: 0.21}
  nominal:
    lengths: {l11: 0.2, l12: 0.2, l22: 0.2, l21: 0.2, l31: 0.2, l32: 0.2, l0: 0.1}
    masses: {AB: 0.2, BC: 0.2, CD: 0.2, DE: 0.2, FG: 0.2, GC: 0.2}
# Elbows B and D outward as on the five-bar, elbow G to the right of line FC.
initial_guess: {A: 100 deg, B: -70 deg, E: 60 deg, D: 60 deg, F: -30 deg, G: -120 deg}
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
