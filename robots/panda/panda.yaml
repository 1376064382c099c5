# example-robot-data's Franka Emika Panda, a serial arm of 7 revolute joints, with
# the full pose of its tool centre point as the task: a redundant task (6 task
# coordinates, 7 joints), whose null space the controllers hold near the start
# posture (docs/redundancy.md). The two finger joints are fixed.
#
# One length, the forearm (elbow to wrist, panda_joint5's offset along y), is a
# kinematic parameter for the adaptive controller; the 'nominal' set, the
# controller's model, has it 14 mm short.
name: panda
description: Franka Emika Panda (example-robot-data), 7 joints, fingers fixed; 6-D pose task (redundant).
source: {example_robot_data: panda}
joints: {panda_finger_joint1: fixed, panda_finger_joint2: fixed}
actuated: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
end_effector:
  frame: panda_hand_tcp
  task: [pose]
parameters:
  forearm: {joint: panda_joint5, axis: y}
parameter_sets:
  actual:
    lengths: {forearm: 0.384}
  nominal:
    lengths: {forearm: 0.37}
urdf_parameter_set: actual
# the "ready" posture
initial_guess: {panda_joint1: 0 deg, panda_joint2: -45 deg, panda_joint3: 0 deg, panda_joint4: -135 deg,
                panda_joint5: 0 deg, panda_joint6: 90 deg, panda_joint7: 45 deg}
scenarios:
  default: setpoint
  adaptation: {uncertain: [forearm], inertia: general, nominal: nominal}
  setpoint:
    reference: {type: setpoint, xyz: [0.35, 0.1, 0.45], rpy: [180 deg, 0 deg, 10 deg]}
    start: {panda_joint1: 0 deg, panda_joint2: -45 deg, panda_joint3: 0 deg, panda_joint4: -135 deg,
            panda_joint5: 0 deg, panda_joint6: 90 deg, panda_joint7: 45 deg}
    duration: 10.0
