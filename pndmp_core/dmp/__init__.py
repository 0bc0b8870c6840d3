r"""Discrete DMP: canonical system, force extraction, integrators, rollout (docs/method.md, 1).

Notation, shared by every module of this package:

- :math:`t` time in seconds, :math:`T` the duration, :math:`x = (t - t_0) / T \in [0, 1]`
  normalised time; ``'`` is :math:`d/dx` (so :math:`y' = T \dot y`, :math:`y'' = T^2 \ddot y`).
- :math:`s = \exp(-\alpha_s x)` the phase of the one canonical system shared by all
  dimensions, :math:`s(1) = s_{end}`, :math:`\alpha_s = -\ln s_{end}`.
- :math:`y` position (n_dims components), :math:`y_0` start, :math:`g` goal, :math:`e = y - g`.
- :math:`K` stiffness, :math:`D` damping (default :math:`2\sqrt{K}`).
- Transformation system: :math:`y'' = K (g - y) - D y' + s f(s)`.
- :math:`f` the forcing term; :math:`a = s f` the *applied* forcing (what the system receives,
  bounded, units of :math:`K \times` position).
- Shapes: ``n_samples`` (demonstration), ``n_steps`` (reproduction grid), ``n_dims``.

Decisions (see the function docstrings for the measurements):

- Force extraction uses the raw positions and Savitzky-Golay derivatives (window 11, order 4,
  ``mode="interp"``) by default; both :math:`f` and :math:`a = s f` are returned.
- Amplitude scaling divides by :math:`g - y_0` at extraction (dimensions above a threshold
  relative to the demonstration's extent); at reproduction the *caller* multiplies the applied
  forcing by :func:`amplitude_factors` of the new start and goal; :func:`rollout` never scales.
- :func:`rollout` is exact for an input linear between samples (first-order hold) and starts
  at rest unless ``initial_velocity`` is given; ``settle`` continues the forcing as
  :math:`a(x) = a(1) e^{-\alpha_s (x - 1)}` past :math:`x = 1`.

Public API: :class:`DMPSettings`, :func:`phase`, :func:`phase_to_time`, :func:`time_grid`,
:func:`extract_forcing` / :class:`ForcingSamples`, :func:`scaled_dimensions`,
:func:`amplitude_factors`, :func:`rollout` / :class:`RolloutResult`, :data:`INTEGRATORS`,
:func:`discretise`.

Orientation (docs/method.md, 1.8; quaternions in ROS order x, y, z, w): the quaternion DMP
(:func:`extract_orientation_forcing` / :class:`OrientationForcingSamples`,
:func:`orientation_rollout` / :class:`OrientationRolloutResult`,
:data:`ORIENTATION_INTEGRATORS`, :func:`angular_velocities`), on the same phase and settings as
the positions; its learned forcing term :class:`OrientationGMR`; quaternion utilities
:func:`quaternion_multiply`, :func:`quaternion_conjugate`, :func:`quaternion_log`,
:func:`quaternion_exp`, :func:`orientation_error`, :func:`quaternion_distance`,
:func:`make_sign_continuous`, :func:`mean_quaternion`, :func:`resample_quaternions`,
:func:`check_quaternions`.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from ._canonical import phase, phase_to_time, time_grid
from ._forcing import (ForcingSamples, amplitude_factors, differentiate, extract_forcing,
                       scaled_dimensions)
from ._integrators import INTEGRATORS, discretise
from ._orientation import (ORIENTATION_INTEGRATORS, OrientationForcingSamples,
                           OrientationRolloutResult, angular_velocities,
                           extract_orientation_forcing, orientation_rollout)
from ._orientation_gmr import OrientationGMR
from ._quaternion import (check_quaternions, make_sign_continuous, mean_quaternion,
                          orientation_error, quaternion_conjugate, quaternion_distance,
                          quaternion_exp, quaternion_log, quaternion_multiply,
                          resample_quaternions)
from ._rollout import RolloutResult, rollout
from ._settings import DIFFERENTIATORS, DMPSettings

__all__ = [
    "DIFFERENTIATORS",
    "DMPSettings",
    "ForcingSamples",
    "INTEGRATORS",
    "ORIENTATION_INTEGRATORS",
    "OrientationForcingSamples",
    "OrientationGMR",
    "OrientationRolloutResult",
    "RolloutResult",
    "amplitude_factors",
    "angular_velocities",
    "check_quaternions",
    "differentiate",
    "discretise",
    "extract_forcing",
    "extract_orientation_forcing",
    "make_sign_continuous",
    "mean_quaternion",
    "orientation_error",
    "orientation_rollout",
    "phase",
    "phase_to_time",
    "quaternion_conjugate",
    "quaternion_distance",
    "quaternion_exp",
    "quaternion_log",
    "quaternion_multiply",
    "resample_quaternions",
    "rollout",
    "scaled_dimensions",
    "time_grid",
]
