# A 6-UPS Stewart-Gough platform: six legs from the base to the platform, each a
# universal joint at the base, a cylinder, an actuated prismatic joint (the leg
# length) and a piston whose tip is a ball joint on the platform. Gravity along -z.
# The task is the full pose of a point above the platform's centre.
#
# One leg URDF (leg.urdf) is mounted six times. Base attachment b_i is on a circle
# of radius r_base, platform attachment a_i on one of radius r_platform, in pairs
# 30 deg apart around 120 deg spacings: b_i at -15, 15, 105, 135, 225, 255 deg,
# a_i at -45, 45, 75, 165, 195, 285 deg, leg i joining b_i to a_i. At the home pose
# the platform is level, its joint plane 0.5 m above the base's.
#
# In each leg's frame z points along the leg at the home pose (the mount rpy below),
# so the universal joint (the URDF revolute 'u', converted to 'u' about x then
# 'u_y' about y) is at zero there. The prismatic joint 'slider' (along z) carries
# the piston,
# whose frame origin is the leg's tip: the actuated coordinate is the leg length,
# U centre to ball centre. Cylinder and piston are uniform rods 0.3 m long.
#
# The platform (platform.urdf) hangs on leg 1's tip through a ball joint (its mount
# joint, converted to spherical: a quaternion, no gimbal lock), at the identity at
# the home pose, where the platform frame is the world's. Its frames: attachment 1
# at the ball's centre, the
# plate's centre -a_1 from there, the task frame 'centre' h_tool above the plate's centre. The
# tips of legs 2-6 close on attachments 2-6 with point closures (ball joints).
# Mobility: 6 x 3 + 3 = 21 velocities, 5 x 3 = 15 closure rows, 6 actuators.
#
# The URDFs are written by generate.py from the 'nominal' set, which also checks
# the leg entries and the initial guess below against it. 'actual' is the robot as
# built: each length a few percent off, each mass about 10 % off.
name: stewart
description: 6-UPS Stewart-Gough platform, six actuated legs, full platform pose as task.
legs:
  - {urdf: leg.urdf, prefix: leg1_, xyz: [0.2897777478867205, -0.07764571353075622, 0.0],
     rpy: [0.05677951110663981, -0.35158995269517, -0.010088287766602644]}
  - {urdf: leg.urdf, prefix: leg2_, xyz: [0.2897777478867205, 0.07764571353075622, 0.0],
     rpy: [-0.05677951110663981, -0.35158995269517035, 0.010088287766602831]}
  - {urdf: leg.urdf, prefix: leg3_, xyz: [-0.07764571353075625, 0.2897777478867205, 0.0],
     rpy: [0.28205239908274615, 0.2201080851152386, 0.03137264235104202]}
  - {urdf: leg.urdf, prefix: leg4_, xyz: [-0.21213203435596423, 0.21213203435596426, 0.0],
     rpy: [0.3336590474836203, 0.1263920791224528, 0.021311327479894823]}
  - {urdf: leg.urdf, prefix: leg5_, xyz: [-0.2121320343559643, -0.21213203435596423, 0.0],
     rpy: [-0.3336590474836201, 0.12639207912245265, -0.02131132747989506]}
  - {urdf: leg.urdf, prefix: leg6_, xyz: [-0.07764571353075618, -0.2897777478867205, 0.0],
     rpy: [-0.28205239908274615, 0.22010808511523816, -0.03137264235104187]}
  - {urdf: platform.urdf, prefix: platform_, parent: leg1_piston, joint: revolute, axis: [1.0, 0.0, 0.0],
     rpy: [-0.05677951110663981, 0.35158995269517, -0.010088287766602644]}
gravity: [0.0, 0.0, -9.81]
joints: {leg1_u: universal_xy, leg2_u: universal_xy, leg3_u: universal_xy, leg4_u: universal_xy,
         leg5_u: universal_xy, leg6_u: universal_xy, platform_mount: spherical}
actuated: [leg1_slider, leg2_slider, leg3_slider, leg4_slider, leg5_slider, leg6_slider]
closures:
  - {name: S2, frames: [leg2_piston, platform_attach2], type: point}
  - {name: S3, frames: [leg3_piston, platform_attach3], type: point}
  - {name: S4, frames: [leg4_piston, platform_attach4], type: point}
  - {name: S5, frames: [leg5_piston, platform_attach5], type: point}
  - {name: S6, frames: [leg6_piston, platform_attach6], type: point}
end_effector:
  frame: platform_centre
  task: [pose]
parameters:
  # base circle radius: each leg's mount frame and first U joint, at the angle of b_i
  # (the factors are cos and sin of it)
  r_base:
    - {joint: leg1_mount, axis: x, scale: 0.9659258262890683}
    - {joint: leg1_mount, axis: y, scale: -0.25881904510252074}
    - {joint: leg1_u, axis: x, scale: 0.9659258262890683}
    - {joint: leg1_u, axis: y, scale: -0.25881904510252074}
    - {joint: leg2_mount, axis: x, scale: 0.9659258262890683}
    - {joint: leg2_mount, axis: y, scale: 0.25881904510252074}
    - {joint: leg2_u, axis: x, scale: 0.9659258262890683}
    - {joint: leg2_u, axis: y, scale: 0.25881904510252074}
    - {joint: leg3_mount, axis: x, scale: -0.25881904510252085}
    - {joint: leg3_mount, axis: y, scale: 0.9659258262890683}
    - {joint: leg3_u, axis: x, scale: -0.25881904510252085}
    - {joint: leg3_u, axis: y, scale: 0.9659258262890683}
    - {joint: leg4_mount, axis: x, scale: -0.7071067811865475}
    - {joint: leg4_mount, axis: y, scale: 0.7071067811865476}
    - {joint: leg4_u, axis: x, scale: -0.7071067811865475}
    - {joint: leg4_u, axis: y, scale: 0.7071067811865476}
    - {joint: leg5_mount, axis: x, scale: -0.7071067811865477}
    - {joint: leg5_mount, axis: y, scale: -0.7071067811865475}
    - {joint: leg5_u, axis: x, scale: -0.7071067811865477}
    - {joint: leg5_u, axis: y, scale: -0.7071067811865475}
    - {joint: leg6_mount, axis: x, scale: -0.25881904510252063}
    - {joint: leg6_mount, axis: y, scale: -0.9659258262890683}
    - {joint: leg6_u, axis: x, scale: -0.25881904510252063}
    - {joint: leg6_u, axis: y, scale: -0.9659258262890683}
  # platform circle radius. The plate hangs on attachment 1 at -a_1 (factors
  # -cos, -sin of a_1's angle); attachment i at a_i - a_1 (factors cos - cos and
  # sin - sin; attachment 2's x offset is zero for every radius, so unbound).
  r_platform:
    - {joint: platform_attach1_plate, axis: x, scale: -0.7071067811865476}
    - {joint: platform_attach1_plate, axis: y, scale: 0.7071067811865475}
    - {joint: platform_attach1_attach2, axis: y, scale: 1.414213562373095}
    - {joint: platform_attach1_attach3, axis: x, scale: -0.44828773608402683}
    - {joint: platform_attach1_attach3, axis: y, scale: 1.6730326074756157}
    - {joint: platform_attach1_attach4, axis: x, scale: -1.6730326074756157}
    - {joint: platform_attach1_attach4, axis: y, scale: 0.9659258262890684}
    - {joint: platform_attach1_attach5, axis: x, scale: -1.6730326074756159}
    - {joint: platform_attach1_attach5, axis: y, scale: 0.44828773608402667}
    - {joint: platform_attach1_attach6, axis: x, scale: -0.4482877360840273}
    - {joint: platform_attach1_attach6, axis: y, scale: -0.25881904510252096}
  # height of the task point above the plate's centre (the joint plane)
  h_tool: {joint: platform_plate_centre, axis: z}
rods:
  leg1_cylinder: [leg1_u_y, leg1_cylinder_end]
  leg1_piston: [leg1_piston_foot, leg1_piston]
  leg2_cylinder: [leg2_u_y, leg2_cylinder_end]
  leg2_piston: [leg2_piston_foot, leg2_piston]
  leg3_cylinder: [leg3_u_y, leg3_cylinder_end]
  leg3_piston: [leg3_piston_foot, leg3_piston]
  leg4_cylinder: [leg4_u_y, leg4_cylinder_end]
  leg4_piston: [leg4_piston_foot, leg4_piston]
  leg5_cylinder: [leg5_u_y, leg5_cylinder_end]
  leg5_piston: [leg5_piston_foot, leg5_piston]
  leg6_cylinder: [leg6_u_y, leg6_cylinder_end]
  leg6_piston: [leg6_piston_foot, leg6_piston]
parameter_sets:
  actual:    # as built
    lengths: {r_base: 0.303, r_platform: 0.148, h_tool: 0.052}
    masses: {leg1_cylinder: 0.38, leg2_cylinder: 0.32, leg3_cylinder: 0.37, leg4_cylinder: 0.33,
             leg5_cylinder: 0.385, leg6_cylinder: 0.34,
             leg1_piston: 0.22, leg2_piston: 0.18, leg3_piston: 0.215, leg4_piston: 0.185,
             leg5_piston: 0.21, leg6_piston: 0.19, platform_plate: 3.3}
  nominal:   # design values (written into the URDFs)
    lengths: {r_base: 0.3, r_platform: 0.15, h_tool: 0.05}
    masses: {leg1_cylinder: 0.35, leg2_cylinder: 0.35, leg3_cylinder: 0.35, leg4_cylinder: 0.35,
             leg5_cylinder: 0.35, leg6_cylinder: 0.35,
             leg1_piston: 0.2, leg2_piston: 0.2, leg3_piston: 0.2, leg4_piston: 0.2,
             leg5_piston: 0.2, leg6_piston: 0.2, platform_plate: 3.0}
urdf_parameter_set: nominal
# Default assembly: every leg at the home length of the nominal set (the U joints
# and the ball joint at zero there).
initial_guess:
  leg1_slider: 0.5334395126529348
  leg2_slider: 0.5334395126529348
  leg3_slider: 0.5334395126529348
  leg4_slider: 0.5334395126529348
  leg5_slider: 0.5334395126529348
  leg6_slider: 0.5334395126529348
# Scenarios. 'pose_setpoint' moves the task frame from the default pose (level,
# 0.5505 m above the base with the actual set) by (12, 10, -12.5) mm, 2.0 cm, and
# turns it by roll 3 deg, pitch -4 deg, 5.0 deg about one axis, from rest.
# 'pose_circle' follows a 2 cm circle at 1 rad/s in a horizontal plane while the
# platform turns at a constant 0.036 rad/s about a tilted axis (21 deg in 10 s).
# The adaptive controllers adapt h_tool, the height of the task point above the
# platform (it enters J_T affinely, and the dynamics not at all); their model is
# the nominal set, every mass about 10 % off. The attachment radii r_base and
# r_platform cannot be adapted: the leg Jacobian's inverse is affine in the
# attachment points, J_T itself is not.
scenarios:
  default: pose_setpoint
  adaptation: {uncertain: [h_tool], inertia: rods, nominal: nominal}
  pose_setpoint:
    reference: {type: setpoint, xyz: [0.012, 0.010, 0.5380], rpy: [3 deg, -4 deg, 0.0]}
    start: {leg1_slider: 0.5334395126529348, leg2_slider: 0.5334395126529348, leg3_slider: 0.5334395126529348,
            leg4_slider: 0.5334395126529348, leg5_slider: 0.5334395126529348, leg6_slider: 0.5334395126529348}
    duration: 10.0
  pose_circle:
    reference: {type: pose_circle, xyz: [0.0, 0.0, 0.55], rpy: [0.0, 0.0, 0.0], radius: 0.02, omega: 1.0,
                angular_velocity: [0.0, 0.02, 0.03], plane: xy}
    start: reference
    duration: 10.0
