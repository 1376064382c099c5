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
initial_guess: {joint1: 0.6 rad, joint2: 0.8 rad}
