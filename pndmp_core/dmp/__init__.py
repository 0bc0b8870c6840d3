r"""Discrete DMP: canonical system, force extraction, integrators, rollout (spec section 1).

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

Public API: :class:`DMPSettings`, :func:`phase`, :func:`phase_to_time`, :func:`time_grid`,
:func:`extract_forcing` / :class:`ForcingSamples`, :func:`scaled_dimensions`,
:func:`amplitude_factors`, :func:`rollout` / :class:`RolloutResult`, :data:`INTEGRATORS`,
:func:`discretise`.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from ._canonical import phase, phase_to_time, time_grid
from ._forcing import (ForcingSamples, amplitude_factors, differentiate, extract_forcing,
                       scaled_dimensions)
from ._integrators import INTEGRATORS, discretise
from ._rollout import RolloutResult, rollout
from ._settings import DIFFERENTIATORS, DMPSettings

__all__ = [
    "DIFFERENTIATORS",
    "DMPSettings",
    "ForcingSamples",
    "INTEGRATORS",
    "RolloutResult",
    "amplitude_factors",
    "differentiate",
    "discretise",
    "extract_forcing",
    "phase",
    "phase_to_time",
    "rollout",
    "scaled_dimensions",
    "time_grid",
]
