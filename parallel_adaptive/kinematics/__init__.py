"""Closed-loop kinematics: a configuration's state, assembly, and the robot.

:mod:`~parallel_adaptive.kinematics.state` computes the constraint Jacobian, the
dependency matrix and the task Jacobian of a configuration (with their rates) into a
:class:`~parallel_adaptive.model.closed_loop.ClosedLoopData`;
:mod:`~parallel_adaptive.kinematics.assembly` solves forward and inverse kinematics;
:mod:`~parallel_adaptive.kinematics.robot` holds
:class:`~parallel_adaptive.kinematics.robot.ParallelRobot` and :func:`~parallel_adaptive.kinematics.robot.load_robot`.
"""
