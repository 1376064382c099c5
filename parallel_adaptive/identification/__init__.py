"""Linear parametrizations of the dynamics and kinematics over uncertain lengths.

:class:`~parallel_adaptive.identification.parametrization.LinearParametrization`
(built step by step by :mod:`~parallel_adaptive.identification.construction`) lifts
the regressors of an inertial model (:mod:`~parallel_adaptive.identification.inertial_model`)
over the uncertain lengths (:mod:`~parallel_adaptive.identification.lifting`, checked by
:mod:`~parallel_adaptive.identification.lifting_checks`), reduces them to base
parameters (:mod:`~parallel_adaptive.identification.base_parameters`) and evaluates
them per step in one batch (:mod:`~parallel_adaptive.identification.sample_batch`,
its modes in :mod:`~parallel_adaptive.identification.sample_batch_modes`, its maps in
:mod:`~parallel_adaptive.identification.sample_batch_maps`).
"""
