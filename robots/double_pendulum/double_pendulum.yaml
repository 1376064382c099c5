# example-robot-data's double pendulum, loaded through the same API as the
# parallel robots: the degenerate case with no closure (P = I). The sidecar adds an
# end-effector frame at the tip of link2; the pendulum swings about x, so the task
# is the tip's in-plane coordinates (y, z).
name: double_pendulum
description: Serial double pendulum from example-robot-data (no closure).
source: {example_robot_data: double_pendulum}
actuated: [joint1, joint2]
frames:
  tip: {parent: link2, xyz: [-0.005, 0.0, 0.2]}
end_effector:
  frame: tip
  task: [y, z]
parameters:
  l1: {joint: joint2, axis: z}   # joint1 -> joint2 offset along the link
# 'actual' is example-robot-data's model as shipped (l1 = 0.1 m, its link masses);
# 'nominal' is a controller's belief: l1 3 % short, link1 10 % light, link2 10 %
# heavy (a body's mass scales its rotational inertia, its centre of mass is kept).
parameter_sets:
  actual:
    lengths: {l1: 0.1}
    masses: {link1: 0.26703, link2: 0.33238}
  nominal:
    lengths: {l1: 0.097}
    masses: {link1: 0.24, link2: 0.366}
urdf_parameter_set: actual
initial_guess: {joint1: 0.6 rad, joint2: 0.8 rad}
# Default scenario: a set point about 3 cm from the default tip position in y and
# z, reached from the default configuration at rest. There are no rods, so the
# controllers adapt Pinocchio's 10 inertial parameters per link (base parameters)
# and the length l1; their model is the nominal set with every mass 10 % heavier
# (link1 1 % light, link2 21 % heavy in all). The paper's gains (beta1 = beta2 =
# k1 = k2 = 1) suit this robot: backstepping stays below 1 mm from t = 3.6 s on.
scenarios:
  default: setpoint
  adaptation: {uncertain: [l1], inertia: general, nominal: nominal, mass_error: 0.1}
  setpoint:
    reference: {type: setpoint, x: [-0.22, 0.18]}
    start: {joint1: 0.6 rad, joint2: 0.8 rad}
    duration: 12.0
