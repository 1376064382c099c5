"""Robot descriptions: the sidecar read and checked, its URDFs composed into one Pinocchio tree.

:mod:`~parallel_adaptive.description.sidecar` reads a sidecar into a
:class:`~parallel_adaptive.description.sidecar.RobotDescription` (its values through
:mod:`~parallel_adaptive.description.values`, the YAML through
:mod:`~parallel_adaptive.description.yaml_loader`, the scenarios checked by
:mod:`~parallel_adaptive.description.scenarios`);
:mod:`~parallel_adaptive.description.blueprint` compiles it to a Pinocchio tree
(:mod:`~parallel_adaptive.description.notes` notes what the reading let pass, for the
errors of a robot that then does not assemble);
:mod:`~parallel_adaptive.description.urdf_writer` writes the shipped robots' URDFs.
"""
