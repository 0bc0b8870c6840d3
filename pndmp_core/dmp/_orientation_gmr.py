r"""The learned orientation forcing term: a Gaussian mixture over [s, a], GMR on the phase.

The orientation counterpart of PNDMP's position forcing (docs/method.md, 1.8 and 2): every
demonstration's orientation forcing (:func:`~pndmp_core.dmp.extract_orientation_forcing`,
three rotation-vector components) becomes samples :math:`[s_m, a_m]`, a mixture over them is
fitted by EM (``PNGaussianMixture`` at ``negative_weight=0``, phase-bin initialisation), and
:math:`\mathrm E[a \mid s]` (GMR) drives :func:`~pndmp_core.dmp.orientation_rollout`.

Negatives do not enter: a negative demonstration says where a *path* failed (a contact, a
clearance), nothing about the hand's orientation, so the orientation is learned from the
positives alone and does not depend on the negative weight.
"""
from __future__ import annotations

import numbers

import numpy as np

from ..gmr import gmr_condition
from ..mixture import PNGaussianMixture
from ..validation import check_is_fitted, check_option, check_scalar
from ._canonical import phase
from ._orientation import (_END_ATOL, EDGE_MODES, extract_orientation_forcing,
                           orientation_rollout)
from ._quaternion import check_quaternions, mean_quaternion
from ._settings import DMPSettings

__all__ = ["OrientationGMR"]

_FORCE_TARGETS = ("applied", "raw")


class OrientationGMR:
    r"""Orientation primitive learned from demonstrations: GMR forcing of a quaternion DMP.

    Parameters
    ----------
    n_components : int, default=10
        Gaussian components of the mixture over :math:`[s, a_x, a_y, a_z]`.
    force_target : {"applied", "raw"}, default="applied"
        Regression target: the applied forcing :math:`s f` or :math:`f` itself, as for the
        positions (docs/method.md, 1.4).
    reg : float, default=1e-6
        Eigenvalue floor of every covariance, standardised units.
    tol : float, default=1e-6
        EM convergence tolerance on the per-sample log-likelihood.
    max_iter : int, default=200
        EM iterations.
    init : {"phase_bins", "pnkmeans", "kmeans"}, default="phase_bins"
        Initialisation of EM (``"phase_bins"`` is deterministic).
    random_state : None, int or Generator, default=None
        Seed of the k-means++ draw (k-means initialisations only).
    edges : {"mirror", "interp"}, default="mirror"
        End treatment of the Savitzky-Golay derivatives at extraction (see
        :func:`~pndmp_core.dmp.angular_velocities`); ``"interp"`` is the positions' choice,
        kept to compare.

    Attributes
    ----------
    settings_ : DMPSettings
        Stiffness, damping, phase and differentiator (those of the positions in a PNDMP).
    weights_ : ndarray of shape (n_components,)
    means_ : ndarray of shape (n_components, 4)
    covariances_ : ndarray of shape (n_components, 4, 4)
        The mixture over :math:`[s, \text{target}]`, data units (target in rad / normalised
        time^2).
    samples_ : list of ndarray of shape (n_samples, 4)
        :math:`[s, \text{target}]` of every demonstration (kept for :meth:`partial_fit`).
    starts_, goals_ : ndarray of shape (n_demos, 4)
        First and last orientation of every demonstration, ROS order (x, y, z, w).
    start_, goal_ : ndarray of shape (4,)
        Their averages (:func:`~pndmp_core.dmp.mean_quaternion`): the default start and goal.

    References
    ----------
    A. Ude, B. Nemec, T. Petric, J. Morimoto, "Orientation in Cartesian space dynamic movement
    primitives", IEEE ICRA 2014, doi:10.1109/ICRA.2014.6907291. Positive and negative
    demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic Systems, 2023,
    doi:10.1177/17298806231152997.
    """

    def __init__(self, n_components=10, *, force_target="applied", reg=1e-6, tol=1e-6,
                 max_iter=200, init="phase_bins", random_state=None, edges="mirror"):
        self.n_components = n_components
        self.force_target = force_target
        self.reg = reg
        self.tol = tol
        self.max_iter = max_iter
        self.init = init
        self.random_state = random_state
        self.edges = edges

    def _samples(self, times, orientations, name):
        """Force samples, starts and goals of demonstrations given as times and quaternions."""
        times, orientations = list(times), list(orientations)
        if len(times) != len(orientations):
            raise ValueError(
                f"{name} must have one orientation path per time array, got "
                f"{len(orientations)} paths for {len(times)} time arrays.")
        samples, starts, goals = [], [], []
        for i, (t, q) in enumerate(zip(times, orientations)):
            q = check_quaternions(q, f"{name}[{i}]")
            forcing = extract_orientation_forcing(t, q, self.settings_, edges=self.edges)
            target = forcing.applied if self.force_target == "applied" else forcing.force
            samples.append(np.column_stack([forcing.phase, target]))
            starts.append(forcing.start)
            goals.append(forcing.goal)
        return samples, starts, goals

    def fit(self, times, orientations, settings=None):
        """Learn the orientation forcing term from demonstrations.

        Parameters
        ----------
        times : sequence of array-like of shape (n_samples,)
            Sample times of each demonstration, seconds (uniform for the Savitzky-Golay
            differentiator).
        orientations : sequence of array-like of shape (n_samples, 4)
            Orientations of each demonstration at its times, unit quaternions in ROS order
            (x, y, z, w).
        settings : DMPSettings, optional
            Default ``DMPSettings()``.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            No demonstration, mismatched counts or shapes, non-unit quaternions (see
            :func:`~pndmp_core.dmp.extract_orientation_forcing`).
        """
        check_scalar(self.n_components, "n_components", kind=numbers.Integral, low=1)
        check_option(self.force_target, "force_target", _FORCE_TARGETS)
        check_option(self.edges, "edges", EDGE_MODES)
        settings = DMPSettings() if settings is None else settings
        if not isinstance(settings, DMPSettings):
            raise TypeError(f"settings must be a DMPSettings, got {type(settings).__name__}.")
        self.settings_ = settings
        samples, starts, goals = self._samples(times, orientations, "orientations")
        if not samples:
            raise ValueError("orientations must contain at least one demonstration, got 0.")
        return self._fit(samples, starts, goals)

    def partial_fit(self, times, orientations):
        """Add demonstrations (the forms of :meth:`fit`) and refit the mixture.

        Returns
        -------
        self
        """
        check_is_fitted(self, "weights_")
        samples, starts, goals = self._samples(times, orientations, "orientations")
        return self._fit(self.samples_ + samples, list(self.starts_) + starts,
                         list(self.goals_) + goals)

    def _fit(self, samples, starts, goals):
        mixture = PNGaussianMixture(
            self.n_components, negative_weight=0.0, reg=self.reg, tol=self.tol,
            max_iter=self.max_iter, init=self.init, random_state=self.random_state,
        ).fit(np.vstack(samples))
        return self._set_state(samples, np.array(starts), np.array(goals), mixture.weights_,
                               mixture.means_, mixture.covariances_)

    def _set_state(self, samples, starts, goals, weights, means, covariances):
        self.samples_ = list(samples)
        self.starts_, self.goals_ = starts, goals
        self.start_, self.goal_ = mean_quaternion(starts), mean_quaternion(goals)
        self.weights_, self.means_, self.covariances_ = weights, means, covariances
        self._conditioner = gmr_condition(weights, means, covariances, [0], [1, 2, 3])
        return self

    def applied_forcing(self, times, duration=None):
        r"""Applied forcing :math:`a = s\, \mathrm E[f \mid s]` on a time grid (GMR).

        Past :math:`x = 1` the forcing continues as :math:`a(1) e^{-\alpha_s (x - 1)}`, as the
        position rollout continues its own while it settles.

        Parameters
        ----------
        times : ndarray of shape (n_steps,)
            Increasing times in seconds, from the start of the movement.
        duration : float, optional
            :math:`T`, seconds; default ``times[-1] - times[0]``.

        Returns
        -------
        ndarray of shape (n_steps, 3)
            rad / normalised time^2, world frame.
        """
        check_is_fitted(self, "weights_")
        times = np.asarray(times, dtype=float)
        duration = float(times[-1] - times[0]) if duration is None else float(duration)
        alpha = self.settings_.alpha_s
        x = (times - times[0]) / duration
        n_nominal = int(np.count_nonzero(x <= 1.0 + _END_ATOL))
        x_nominal = np.minimum(x[:n_nominal], 1.0)
        s = phase(x_nominal, alpha)
        mean = self._conditioner.predict(s[:, None], return_covariance=False)
        applied = mean if self.force_target == "applied" else s[:, None] * mean
        if n_nominal == len(x):
            return applied
        tail = applied[-1] * np.exp(-alpha * (x[n_nominal:] - 1.0))[:, None]
        return np.concatenate([applied, tail])

    def generate(self, times, start=None, goal=None, *, duration=None, method="splitting"):
        """Orientation path on a time grid, from ``start`` towards ``goal``.

        Parameters
        ----------
        times : array-like of shape (n_steps,)
            Increasing times in seconds (may run past ``duration``: a settling tail).
        start, goal : array-like of shape (4,), optional
            Unit quaternions in ROS order (x, y, z, w); default :attr:`start_` and
            :attr:`goal_`.
        duration : float, optional
            :math:`T` in seconds; default ``times[-1] - times[0]``.
        method : {"splitting", "euler"}, default="splitting"
            See :func:`~pndmp_core.dmp.orientation_rollout`.

        Returns
        -------
        OrientationRolloutResult
        """
        check_is_fitted(self, "weights_")
        start = self.start_ if start is None else start
        goal = self.goal_ if goal is None else goal
        times = np.asarray(times, dtype=float)
        return orientation_rollout(start, goal, times, self.applied_forcing(times, duration),
                                   self.settings_, method=method, duration=duration)

    def get_params(self):
        """Hyperparameters as a dict."""
        return {name: getattr(self, name) for name in
                ("n_components", "force_target", "reg", "tol", "max_iter", "init",
                 "random_state", "edges")}

    def to_dict(self):
        """The fitted state as a JSON-able dict (floats exact in their shortest repr)."""
        check_is_fitted(self, "weights_")
        params = self.get_params()
        if not (params["random_state"] is None or isinstance(params["random_state"], int)):
            params["random_state"] = None
        return {
            "hyperparameters": params,
            "dmp_settings": self.settings_.to_dict(),
            "weights": self.weights_.tolist(),
            "means": self.means_.tolist(),
            "covariances": self.covariances_.tolist(),
            "samples": [a.tolist() for a in self.samples_],
            "starts": self.starts_.tolist(),
            "goals": self.goals_.tolist(),
        }

    @classmethod
    def from_dict(cls, d):
        """Rebuild a fitted :class:`OrientationGMR` from :meth:`to_dict` output.

        Raises
        ------
        KeyError
            A missing field.
        """
        model = cls(**d["hyperparameters"])
        model.settings_ = DMPSettings.from_dict(d["dmp_settings"])
        return model._set_state(
            [np.asarray(a, dtype=float) for a in d["samples"]],
            np.asarray(d["starts"], dtype=float), np.asarray(d["goals"], dtype=float),
            np.asarray(d["weights"], dtype=float), np.asarray(d["means"], dtype=float),
            np.asarray(d["covariances"], dtype=float))
