"""pndmp_core: positive-and-negative-demonstration DMP, without ROS.

Notation (spec ../shared/docs/pndmp-spec.md): x = t / T normalised time, s = exp(-alpha_s x)
the phase, y position, g goal, f forcing term, lambda the negative weight.
"""
__version__ = "0.1.0"
