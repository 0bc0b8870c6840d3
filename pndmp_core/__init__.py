"""pndmp_core: positive-and-negative-demonstration DMP, without ROS.

Notation (docs/method.md): x = t / T normalised time, s = exp(-alpha_s x)
the phase, y position, y0 start, g goal, f forcing term, lambda the negative weight
(``negative_weight``), rho the mass floor, kappa the trust region.

Public API::

    PNDMP              the estimator: fit(positives, negatives), generate(start, goal, ...);
                       positives may carry orientations (quaternions x, y, z, w): then
                       generate(..., goal_orientation=...) fills Trajectory.orientation
    Trajectory         what generate returns
    PNGaussianMixture  the mixture trained by PNEM (EM at negative_weight = 0)
    gmr_predict        Gaussian mixture regression
    LambdaPath         mixture parameters along the negative-weight grid
"""
from ._version import __version__
from .extrapolation import LambdaPath  # noqa: E402
from .gmr import gmr_predict  # noqa: E402
from .mixture import PNGaussianMixture  # noqa: E402
from .pndmp import PNDMP  # noqa: E402
from .trajectory import Trajectory  # noqa: E402

__all__ = ["PNDMP", "Trajectory", "PNGaussianMixture", "gmr_predict", "LambdaPath",
           "__version__"]
