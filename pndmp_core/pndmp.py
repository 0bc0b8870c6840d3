"""The PNDMP estimator: a DMP whose forcing term is a mixture trained by PNEM.

Pipeline (docs/method.md, sections 0-6):

1. every demonstration is resampled to ``n_points`` uniform times and turned into force
   samples ``[s_m, target_m]`` by :func:`pndmp_core.dmp.extract_forcing` with its own start,
   goal and duration (negatives too);
2. the mixture is trained along a lambda path: plain EM on the positives at lambda = 0 (from
   K equal-count phase bins by default), then PNEM at each grid value up to
   ``negative_weight``, each warm-started from the previous one
   (:func:`pndmp_core.extrapolation.fit_lambda_path`);
3. :meth:`PNDMP.generate` retrieves the forcing term by GMR at every step of the time grid
   and integrates the transformation system with the first-order-hold recurrence;
4. demonstrations that carry orientations (unit quaternions, ROS order x, y, z, w) also train
   a quaternion DMP on the same phase (:class:`pndmp_core.dmp.OrientationGMR`, positives only:
   negatives are about positions), and ``generate`` then fills ``Trajectory.orientation``
   (docs/method.md, 1.8).

The regression target is the *applied* forcing term ``s f`` (``force_target="applied"``, the
default) rather than ``f`` itself, because dividing by ``s`` amplifies the late samples by up
to ``1/s_end`` (docs/method.md, 1.4); the covariance of ``f`` is recovered as
``Cov[s f | s] / s^2``. ``force_target="raw"`` models ``f`` itself.

References
----------
Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced Robotic
Systems, 2023, doi:10.1177/17298806231152997.
"""
from __future__ import annotations

import logging
import numbers

import numpy as np
from scipy.interpolate import make_interp_spline

from .validation import (
    Interval,
    NotFittedError,
    Options,
    check_array,
    check_is_fitted,
    check_scalar,
    validate_parameters,
)
from .dmp import (DIFFERENTIATORS, DMPSettings, OrientationGMR, amplitude_factors,
                  check_quaternions, extract_forcing, phase, rollout, scaled_dimensions,
                  time_grid)
from .dmp._orientation_demos import orientation_paths, split_orientation, split_orientations
from .extrapolation import fit_lambda_path
from .demonstration import Demonstration, as_demonstration
from .gmr import gmr_condition, gmr_condition_stack
from .trajectory import Trajectory

__all__ = ["PNDMP"]

logger = logging.getLogger(__name__)

_FORCE_TARGETS = ("applied", "raw")
_INTEGRATORS = ("foh", "euler")
_INITS = ("phase_bins", "pnkmeans", "kmeans")
_NEGATIVE_COVARIANCES = ("signed", "positive_scatter")
_NEGATIVE_WEIGHTINGS = ("posterior", "density")
# lambdas (and timings) whose conditioner and forcing a model keeps: the guard's whole default
# grid (57 lambdas, bench/ros_plan.py) with room for the fixed lambdas of a plan service
_CACHE_SIZE = 128
# the orientation rollout of each position integrator: both second order, or both Euler
_ORIENTATION_METHODS = {"foh": "splitting", "euler": "euler"}


def _resample(times, positions, n_points):
    """Resample a demonstration to ``n_points`` uniform times with a cubic spline."""
    uniform = np.linspace(0.0, times[-1], n_points)
    if len(times) == n_points and np.allclose(np.diff(times), times[-1] / (n_points - 1)):
        return uniform, positions.copy()
    k = min(3, len(times) - 1)
    return uniform, make_interp_spline(times, positions, k=k, axis=0)(uniform)


class PNDMP:
    """Positive-and-negative-demonstration DMP (scikit-learn style estimator).

    Parameters
    ----------
    n_components : int, default=10
        K, Gaussian components of the forcing-term mixture over ``[s, target]``.
    negative_weight : float, default=0.0
        lambda in [0, 1): weight of all negatives relative to all positives in training, and
        the default lambda of :meth:`generate`.
    n_points : int, default=200
        Samples per demonstration after resampling (>= 3), and default steps of
        :meth:`generate`.
    stiffness : float, default=100.0
        K of the transformation system, 1 / (normalised time)^2, > 0.
    damping : float or None, default=None
        D, 1 / (normalised time), > 0; None means critical damping ``2 sqrt(K)``.
    s_end : float, default=0.01
        Phase at the end of the movement, in (0, 1).
    amplitude_scaling : bool, default=False
        Scale each force by ``g - y0`` per dimension (see
        :class:`pndmp_core.dmp.DMPSettings`).
    scaling_threshold : float or None, default=None
        Fraction of the extent below which a dimension is not amplitude-scaled (>= 0); None
        means the DMPSettings default.
    differentiator : {"savgol", "gradient"}, default="savgol"
        Velocity and acceleration estimate of force extraction.
    force_target : {"applied", "raw"}, default="applied"
        Regression target: the applied forcing term ``s f`` or ``f`` itself.
    mass_floor : float, default=0.5
        rho in (0, 1] of PNEM: ``N_k >= rho N_k^+``.
    covariance_cap : float or None, default=None
        c in [0, 1) of PNEM's ``negative_covariance="signed"``; None: no cap (the mixture's
        default is 0.25; docs/decisions/mix.md).
    negative_covariance : {"signed", "positive_scatter"}, default="positive_scatter"
        Covariance of the signed M-step: the signed scatter, or the positives' scatter about
        the signed mean (docs/decisions/mix.md).
    trust_region : float or None, default=3.0
        kappa > 0: bound of each mean's move from its lambda = 0 value, in lambda = 0 standard
        deviations (Mahalanobis); None: no bound (docs/decisions/mix.md).
    negative_weighting : {"posterior", "density"}, default="posterior"
        Weights of the negatives in the M-step (see PNGaussianMixture).
    gradient_fallback : bool, default=True
        Try a gradient step on the means when the M-step direction cannot be accepted.
    reg : float, default=1e-6
        Eigenvalue floor of every covariance, standardised units, >= 0.
    tol : float, default=1e-6
        Convergence tolerance of the lambda = 0 fit, on the per-sample objective.
    max_iter : int, default=200
        Iterations per fit.
    init : {"phase_bins", "pnkmeans", "kmeans"}, default="phase_bins"
        Initialisation of the lambda = 0 fit: K equal-count phase bins of the positives'
        samples (deterministic), or (PN)Kmeans from k-means++ seeded by ``random_state``.
    n_path_steps : int, default=4
        PNEM fits on the lambda path after lambda = 0 (grid
        ``linspace(0, lambda_top, n_path_steps + 1)``).
    path_tol : float, default=1e-8
        Convergence tolerance of the fits on the path, > 0 (tighter than ``tol``: the
        extrapolation slope amplifies convergence error).
    path_top : float or None, default=None
        lambda_top in [0, 1), the top of the trained path; None means ``negative_weight`` when
        it is positive, otherwise 0.5 when negatives are given, otherwise 0 (one EM fit).
    max_negative_weight : float, default=2.0
        Largest lambda that :meth:`generate` accepts (linear extrapolation beyond lambda_top).
    integrator : {"foh", "euler"}, default="foh"
        First-order-hold recurrence (second order) or semi-implicit Euler (reference).
    settle : bool or float, default=True
        Continue the rollout past ``x = 1`` (forcing decaying with the phase) until position
        error, velocity and forcing are below 1e-3 of the extent, or below the given
        tolerance in position units; False stops at ``x = 1``, where ``y`` is not exactly the
        goal because ``s_end f`` is not 0. See :func:`pndmp_core.dmp.rollout`.
    random_state : None, int >= 0, Generator or RandomState, default=None
        Seed of the k-means++ draw (``init="pnkmeans"`` or "kmeans" only).

    Every parameter is checked at :meth:`fit` against ``_parameter_constraints``
    (TypeError for a wrong type, ValueError for a value out of its domain).

    Attributes
    ----------
    n_dims_ : int
        Number of position dimensions D.
    duration_ : float
        Mean duration of the positive demonstrations, seconds (default of ``generate``).
    path_ : LambdaPath
        Mixture parameters along the lambda grid (standardised frame of the positives).
    mixture_ : PNGaussianMixture
        The fit at lambda_top (the last grid point), with ``n_iter_``, ``converged_``, ...
    fits_ : list of PNGaussianMixture
        Every fit on the path, lambda = 0 first.
    positive_samples_, negative_samples_ : list of ndarray of shape (n_points, 1 + D)
        The force samples ``[s, target]`` of each demonstration (kept for ``partial_fit``).
    positive_paths_ : list of ndarray of shape (n_points, D)
        The resampled positive demonstrations (for shape checks).
    orientation_ : OrientationGMR or None
        The orientation primitive learned from the positives' orientations (same phase,
        stiffness and damping; ``n_components``, ``reg``, ``tol``, ``max_iter``, ``init``),
        with the mean start and goal orientations ``orientation_.start_``/``goal_``; None
        when the positives carry none.

    References
    ----------
    Positive and negative demonstrations-based dynamic motion primitive, Int. J. Advanced
    Robotic Systems, 2023, doi:10.1177/17298806231152997.
    """

    def __init__(self, n_components=10, *, negative_weight=0.0, n_points=200, stiffness=100.0,
                 damping=None, s_end=0.01, amplitude_scaling=False, scaling_threshold=None,
                 differentiator="savgol", force_target="applied", mass_floor=0.5,
                 covariance_cap=None, negative_covariance="positive_scatter", trust_region=3.0,
                 negative_weighting="posterior",
                 gradient_fallback=True, reg=1e-6, tol=1e-6, max_iter=200, init="phase_bins",
                 n_path_steps=4, path_tol=1e-8, path_top=None, max_negative_weight=2.0,
                 integrator="foh", settle=True, random_state=None):
        self.n_components = n_components
        self.negative_weight = negative_weight
        self.n_points = n_points
        self.stiffness = stiffness
        self.damping = damping
        self.s_end = s_end
        self.amplitude_scaling = amplitude_scaling
        self.scaling_threshold = scaling_threshold
        self.differentiator = differentiator
        self.force_target = force_target
        self.mass_floor = mass_floor
        self.covariance_cap = covariance_cap
        self.negative_covariance = negative_covariance
        self.trust_region = trust_region
        self.negative_weighting = negative_weighting
        self.gradient_fallback = gradient_fallback
        self.reg = reg
        self.tol = tol
        self.max_iter = max_iter
        self.init = init
        self.n_path_steps = n_path_steps
        self.path_tol = path_tol
        self.path_top = path_top
        self.max_negative_weight = max_negative_weight
        self.integrator = integrator
        self.settle = settle
        self.random_state = random_state

    # ------------------------------------------------------------------ parameters
    #: allowed forms of every constructor parameter, checked by ``fit``
    #: (see :func:`pndmp_core.validation.validate_parameters`)
    _parameter_constraints = {
        "n_components": [Interval(numbers.Integral, 1)],
        "negative_weight": [Interval(numbers.Real, 0, 1, closed="left")],
        "n_points": [Interval(numbers.Integral, 3)],
        "stiffness": [Interval(numbers.Real, 0, None, closed="neither")],
        "damping": [Interval(numbers.Real, 0, None, closed="neither"), None],
        "s_end": [Interval(numbers.Real, 0, 1, closed="neither")],
        "amplitude_scaling": ["boolean"],
        "scaling_threshold": [Interval(numbers.Real, 0), None],
        "differentiator": [Options(DIFFERENTIATORS)],
        "force_target": [Options(_FORCE_TARGETS)],
        "mass_floor": [Interval(numbers.Real, 0, 1, closed="right")],
        "covariance_cap": [Interval(numbers.Real, 0, 1, closed="left"), None],
        "negative_covariance": [Options(_NEGATIVE_COVARIANCES)],
        "trust_region": [Interval(numbers.Real, 0, None, closed="neither"), None],
        "negative_weighting": [Options(_NEGATIVE_WEIGHTINGS)],
        "gradient_fallback": ["boolean"],
        "reg": [Interval(numbers.Real, 0)],
        "tol": [Interval(numbers.Real, 0)],
        "max_iter": [Interval(numbers.Integral, 1)],
        "init": [Options(_INITS)],
        "n_path_steps": [Interval(numbers.Integral, 1)],
        "path_tol": [Interval(numbers.Real, 0, None, closed="neither")],
        "path_top": [Interval(numbers.Real, 0, 1, closed="left"), None],
        "max_negative_weight": [Interval(numbers.Real, 0)],
        "integrator": [Options(_INTEGRATORS)],
        "settle": ["boolean", Interval(numbers.Real, 0, None, closed="neither")],
        "random_state": [None, "random_state"],
    }
    _PARAM_NAMES = tuple(_parameter_constraints)

    def get_params(self):
        """Hyperparameters as a dict (``random_state`` only if it is None or an int)."""
        params = {name: getattr(self, name) for name in self._PARAM_NAMES}
        if not (params["random_state"] is None or isinstance(params["random_state"], int)):
            params["random_state"] = None
        return params

    def set_params(self, **params):
        """Set hyperparameters by name; unknown names raise ValueError (nothing is set)."""
        unknown = [name for name in params if name not in self._PARAM_NAMES]
        if unknown:
            raise ValueError(
                f"{unknown[0]!r} is not a parameter of PNDMP; valid parameters are "
                f"{', '.join(self._PARAM_NAMES)}."
            )
        for name, value in params.items():
            setattr(self, name, value)
        return self

    def _validate_params(self):
        validate_parameters({name: getattr(self, name) for name in self._PARAM_NAMES},
                            self._parameter_constraints)

    def _settings(self):
        kwargs = dict(stiffness=self.stiffness, damping=self.damping, s_end=self.s_end,
                      amplitude_scaling=self.amplitude_scaling,
                      differentiator=self.differentiator)
        if self.scaling_threshold is not None:
            kwargs["scaling_threshold"] = self.scaling_threshold
        return DMPSettings(**kwargs)

    def _mixture_kwargs(self):
        return dict(mass_floor=self.mass_floor, covariance_cap=self.covariance_cap,
                    negative_covariance=self.negative_covariance,
                    trust_region=self.trust_region, negative_weighting=self.negative_weighting,
                    gradient_fallback=self.gradient_fallback,
                    reg=self.reg, tol=self.tol, max_iter=self.max_iter, init=self.init,
                    random_state=self.random_state)

    # ------------------------------------------------------------------ fitting
    def _demonstrations(self, demos, name, dt, n_dims):
        """Validate and resample demonstrations: list of Demonstration, n_dims."""
        out = []
        for i, demo in enumerate(demos):
            d = as_demonstration(demo, f"{name}[{i}]", dt=dt)
            if n_dims is not None and d.positions.shape[1] != n_dims:
                raise ValueError(
                    f"{name}[{i}] must have {n_dims} dimensions like the first positive "
                    f"demonstration, got {d.positions.shape[1]}."
                )
            n_dims = d.positions.shape[1]
            times, positions = _resample(d.times, d.positions, self.n_points)
            out.append(Demonstration(times, positions, d.start, d.goal))
        return out, n_dims

    def _force_samples(self, demos):
        """Force samples ``[s, target]`` of shape (n_points, 1 + D) per demonstration."""
        samples = []
        for d in demos:
            forcing = extract_forcing(d.times, d.positions, self.settings_, start=d.start,
                                      goal=d.goal, scaled=self.scaled_dims_)
            target = forcing.applied if self.force_target == "applied" else forcing.force
            samples.append(np.column_stack([forcing.phase, target]))
        return samples

    def _path_grid(self, has_negatives):
        if not has_negatives:
            return np.zeros(1)
        top = self.path_top
        if top is None:
            top = self.negative_weight if self.negative_weight > 0 else 0.5
        if top == 0:
            return np.zeros(1)
        return np.linspace(0.0, top, self.n_path_steps + 1)

    def fit(self, positives, negatives=(), *, dt=None, orientations=None):
        """Learn the forcing term from positive and negative demonstrations.

        Parameters
        ----------
        positives : sequence of demonstrations
            Each an array of shape (n_samples, n_dims), sampled uniformly (step ``dt``), a
            tuple ``(times (n_samples,), positions (n_samples, n_dims))`` with times in
            seconds, a mapping with ``positions`` and optional ``times``/``start``/``goal``,
            or a Trajectory (see :mod:`pndmp_core.demonstration`). Resampled to
            ``n_points`` uniform times; forces are extracted with the demonstration's own
            start, goal and duration. A positive may carry its orientations: a tuple
            ``(times, positions, orientations (n_samples, 4))``, a mapping's
            ``"orientations"`` or a Trajectory's ``orientation``.
        negatives : sequence of demonstrations, default=()
            Failed executions, same forms and dimension; give a failed rollout its planned
            goal (a Trajectory carries it). Their orientations, if any, are not used.
        dt : float or None, default=None
            Sampling step in seconds of demonstrations given without times; None means each
            such demonstration lasts 1 s.
        orientations : sequence of array-like of shape (n_samples, 4), optional
            The orientation of each positive demonstration at its sample times, unit
            quaternions in ROS order (x, y, z, w) (norm within 1e-3 of 1), instead of inside
            the demonstrations. Given (every positive or none), they train
            :attr:`orientation_`: a quaternion DMP on the same phase, its forcing term
            regressed by GMR on the phase like the positions', from the positives only.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            Bad demonstrations; orientations for some positives only, of the wrong shape or
            row count, or not unit quaternions.
        """
        self._validate_params()
        positives, quats = split_orientations(list(positives), orientations, "positives")
        negatives = [split_orientation(d, f"negatives[{i}]")[0]
                     for i, d in enumerate(negatives)]
        if len(positives) == 0:
            raise ValueError("positives must contain at least one demonstration, got 0.")
        if dt is not None:
            check_scalar(dt, "dt", low=0.0, low_closed=False)
        settings = self._settings()
        pos, n_dims = self._demonstrations(positives, "positives", dt, None)
        neg, _ = self._demonstrations(negatives, "negatives", dt, n_dims)
        oriented = orientation_paths(positives, quats, "positives", dt, self.n_points)
        # amplitude scaling: one mask for the model, the dimensions that every positive
        # demonstration moves by more than scaling_threshold times its extent
        scaled = np.ones(n_dims, dtype=bool)
        for d in pos:
            extent = float(np.max(np.ptp(d.positions, axis=0)))
            scaled &= scaled_dimensions(d.start, d.goal, extent, settings)
        self.settings_ = settings
        self.scaled_dims_ = scaled
        self.n_dims_ = n_dims
        self.duration_ = float(np.mean([d.duration for d in pos]))
        self.positive_samples_ = self._force_samples(pos)
        self.negative_samples_ = self._force_samples(neg)
        self.positive_paths_ = [d.positions for d in pos]
        self._fit_path(reference=None)
        self.orientation_ = None if oriented is None else OrientationGMR(
            self.n_components, force_target=self.force_target, reg=self.reg, tol=self.tol,
            max_iter=self.max_iter, init=self.init, random_state=self.random_state,
        ).fit(*oriented, settings)
        return self

    def partial_fit(self, positives=(), negatives=(), *, dt=None, replace_negatives=False,
                    orientations=None):
        """Add demonstrations and refit, warm-started from the current model.

        The lambda = 0 fit depends only on the positives: it is kept when no positive is added
        and warm-started from its current parameters otherwise; the PNEM fits along the path
        are then redone by continuation from it with all negatives.

        Parameters
        ----------
        positives, negatives : sequence of demonstrations, default=()
            Demonstrations to add, in the forms :meth:`fit` takes.
        dt : float or None, default=None
            Sampling step in seconds of demonstrations given without times.
        replace_negatives : bool, default=False
            The given ``negatives`` replace the whole negative set instead of being added to
            it (the DAgger target loop: one negative per task, a new one replacing the old);
            the positives are still added.
        orientations : sequence of array-like of shape (n_samples, 4), optional
            Orientations of the added positives (see :meth:`fit`). A model with
            :attr:`orientation_` needs them for every added positive, and refits its
            orientation mixture; a model without cannot take them.

        Returns
        -------
        self
        """
        check_is_fitted(self, "path_")
        self._validate_params()
        positives, quats = split_orientations(list(positives), orientations, "positives")
        negatives = [split_orientation(d, f"negatives[{i}]")[0]
                     for i, d in enumerate(negatives)]
        orientation = getattr(self, "orientation_", None)
        oriented = orientation_paths(positives, quats, "positives", dt, self.n_points)
        if orientation is None and oriented is not None:
            raise ValueError("positives carry orientations, but this model was fitted "
                             "without; call fit with all demonstrations to learn them.")
        if orientation is not None and positives and oriented is None:
            raise ValueError("positives must carry orientations: this model learned "
                             "orientation from every positive demonstration.")
        pos_demos, _ = self._demonstrations(positives, "positives", dt, self.n_dims_)
        neg_demos, _ = self._demonstrations(negatives, "negatives", dt, self.n_dims_)
        pos = self._force_samples(pos_demos)
        self.positive_samples_ = self.positive_samples_ + pos
        neg = self._force_samples(neg_demos)
        self.negative_samples_ = neg if replace_negatives else self.negative_samples_ + neg
        self.positive_paths_ = self.positive_paths_ + [d.positions for d in pos_demos]
        lambda0 = self.path_.at(0.0)
        self._fit_path(reference=None if pos else lambda0, warm=lambda0 if pos else None)
        if oriented is not None:
            orientation.partial_fit(*oriented)
        return self

    def _fit_path(self, reference, warm=None):
        U = np.vstack(self.positive_samples_)
        V = np.vstack(self.negative_samples_) if self.negative_samples_ else None
        grid = self._path_grid(V is not None)
        self.path_, self.fits_ = fit_lambda_path(
            U, V, grid, n_components=self.n_components, mixture_kwargs=self._mixture_kwargs(),
            path_tol=self.path_tol, max_negative_weight=self.max_negative_weight,
            lambda0=reference, lambda0_warm=warm,
        )
        if self.fits_:        # nothing is refitted when neither positives nor negatives change
            self.mixture_ = self.fits_[-1]
        self._conditioners = {}
        self._forcings = {}
        if self.path_.permutations:
            logger.info("lambda path: components re-matched at %d grid steps",
                        len(self.path_.permutations))

    # ------------------------------------------------------------------ generation
    def _conditioner(self, negative_weight):
        cond = self._conditioners.get(negative_weight)
        if cond is None:
            params = self.path_.at(negative_weight)
            D = self.n_dims_
            cond = gmr_condition(params.weights, params.means, params.covariances,
                                 [0], list(range(1, D + 1)))
            if len(self._conditioners) >= _CACHE_SIZE:
                self._conditioners.clear()
            self._conditioners[negative_weight] = cond
        return cond

    def _forcing(self, negative_weight, duration, n_points):
        """Time grid, applied forcing and its covariance before amplitude scaling, cached.

        They depend on lambda, T and n only (not on start and goal), so a plan service that
        answers many requests at one setting computes them once. The arrays are read-only.
        An entry that :meth:`_forcing_many` left without its covariance gets it from the
        conditioning that entry keeps (the GMR of that one lambda, same bits).

        Returns
        -------
        t : ndarray of shape (n_points,)
        applied : ndarray of shape (n_points, n_dims)
        force_cov : ndarray of shape (n_points, n_dims, n_dims)
        """
        key = (negative_weight, duration, n_points)
        cached = self._forcings.get(key)
        if cached is not None and cached[2] is None:         # the mean of a batch only
            t, applied, _, (stack, j, s) = cached
            cov = stack.rows(j, j + 1).predict(s[:, None])[1][0]
            force_cov = cov / np.square(s)[:, None, None] if self.force_target == "applied" \
                else cov
            force_cov.flags.writeable = False
            cached = self._forcings[key] = (t, applied, force_cov)
        elif cached is None:
            settings = self.settings_
            t = time_grid(duration, n_points=n_points)
            s = phase(t / duration, settings.alpha_s)
            mean, cov = self._conditioner(negative_weight).predict(s[:, None])
            if self.force_target == "applied":
                applied, force_cov = mean, cov / np.square(s)[:, None, None]
            else:
                applied, force_cov = s[:, None] * mean, cov
            cached = (t, applied, force_cov)
            for a in cached:
                a.flags.writeable = False
            if len(self._forcings) >= _CACHE_SIZE:
                self._forcings.clear()
            self._forcings[key] = cached
        return cached

    def _forcing_many(self, negative_weights, duration, n_points, covariance=True):
        """Return :meth:`_forcing` of several lambdas, those not cached computed in one go.

        The lambda path's parameters of the missing lambdas (:meth:`LambdaPath.at_many`),
        their conditioning (:func:`pndmp_core.gmr.gmr_condition_stack`) and the GMR at the
        phase samples are each one vectorised computation over lambdas, components and
        samples; each lambda's arrays equal :meth:`_forcing`'s to the bit and go into the same
        cache, so later requests (and :meth:`generate`) reuse them.

        Parameters
        ----------
        negative_weights : sequence of float, length n_lambdas
            Each in [0, max_negative_weight].
        duration : float
            Seconds.
        n_points : int
        covariance : bool, default=True
            Compute the forcing's covariance too. Without, the missing lambdas' entries hold
            None in its place and their conditioning (about half the GMR's work saved:
            positions need only the mean), and :meth:`_forcing` completes an entry when
            :meth:`generate` asks for it.

        Returns
        -------
        list of tuple
            ``(t, applied, force_cov, ...)`` per lambda, as :meth:`_forcing` returns them
            (read-only arrays of shapes (n_points,), (n_points, n_dims),
            (n_points, n_dims, n_dims)); ``force_cov`` may be None when ``covariance`` is
            False.
        """
        cache = self._forcings
        found = {lam: cache.get((lam, duration, n_points)) for lam in negative_weights}
        missing = [lam for lam, cached in found.items()
                   if cached is None or (covariance and cached[2] is None)]
        if missing:
            t = time_grid(duration, n_points=n_points)
            s = phase(t / duration, self.settings_.alpha_s)
            D = self.n_dims_
            stack = gmr_condition_stack(*self.path_.at_many(missing), [0],
                                        list(range(1, D + 1)))
            if covariance:
                mean, cov = stack.predict(s[:, None])        # (L, n, D), (L, n, D, D)
            else:
                mean, cov = stack.predict(s[:, None], return_covariance=False), None
            if self.force_target == "applied":
                applied = mean
                force_cov = None if cov is None else cov / np.square(s)[:, None, None]
            else:
                applied, force_cov = s[:, None] * mean, cov
            t.flags.writeable = False
            for j, lam in enumerate(missing):
                a = applied[j]
                a.flags.writeable = False
                if force_cov is None:
                    found[lam] = (t, a, None, (stack, j, s))
                else:
                    c = force_cov[j]
                    c.flags.writeable = False
                    found[lam] = (t, a, c)
                if len(cache) >= _CACHE_SIZE:
                    cache.clear()
                cache[(lam, duration, n_points)] = found[lam]
        return [found[lam] for lam in negative_weights]

    def _request(self, start, goal, duration, n_points):
        """Check a request: ``(start, goal, duration in s, n_points)`` with the defaults."""
        if not hasattr(self, "path_"):
            raise NotFittedError(
                "This PNDMP instance is not fitted yet; call 'fit' before using 'generate'."
            )
        D = self.n_dims_
        start = check_array(start, "start", ndim=1)
        goal = check_array(goal, "goal", ndim=1)
        if start.shape != (D,):
            raise ValueError(f"start must have shape ({D},), got {start.shape}.")
        if goal.shape != (D,):
            raise ValueError(f"goal must have shape ({D},), got {goal.shape}.")
        T = self.duration_ if duration is None else check_scalar(
            duration, "duration", low=0.0, low_closed=False)
        n = self.n_points if n_points is None else check_scalar(
            n_points, "n_points", kind=numbers.Integral, low=2)
        return start, goal, float(T), int(n)

    def generate_positions(self, start, goal, negative_weights, duration=None, n_points=None):
        """Generate the positions up to ``x = 1`` of the plans at several lambdas, in one batch.

        For every ``lam`` of ``negative_weights`` the result is
        ``generate(start, goal, duration, n_points, lam).position[:n_points]`` to the last
        bit: the forcings of all lambdas (cached per lambda, see :meth:`generate`; those not
        cached yet computed together, one GMR over lambdas, components and samples, equal to
        the per-lambda ones to the bit) are stacked as the columns of one applied forcing, and
        one rollout without settling runs the same recurrence on every column. Settling only
        appends samples after ``x = 1`` (the rollout is causal), so the positions before are
        those of :meth:`generate` with or without it.
        The shape guard's line search judges its candidate lambdas with this
        (:func:`pndmp_core.dagger.guard_line_search`).

        Parameters
        ----------
        start, goal : array-like of shape (n_dims,)
            Start and goal positions.
        negative_weights : array-like of float, shape (n_lambdas,)
            lambda* of each plan, each in [0, max_negative_weight].
        duration : float or None, default=None
            Duration in seconds; None means ``duration_``.
        n_points : int or None, default=None
            Number of time steps; None means ``n_points``.

        Returns
        -------
        positions : ndarray of shape (n_lambdas, n_points, n_dims)
            Position units; ``positions[:, 0]`` is ``start``.
        """
        start, goal, T, n = self._request(start, goal, duration, n_points)
        lams = np.atleast_1d(np.asarray(negative_weights, dtype=float))
        if lams.ndim != 1:
            raise ValueError(f"negative_weights must be 1-D, got shape {lams.shape}.")
        lams = [float(check_scalar(float(lam), "negative_weight", low=0.0)) for lam in lams]
        D = self.n_dims_
        if not lams:
            return np.zeros((0, n, D))
        forcings = self._forcing_many(lams, T, n, covariance=False)
        applied = np.concatenate([f[1] for f in forcings], axis=1)      # (n, n_lambdas D)
        if np.any(self.scaled_dims_):
            applied = applied * np.tile(amplitude_factors(start, goal, self.scaled_dims_),
                                        len(lams))
        L = len(lams)
        result = rollout(np.tile(start, L), np.tile(goal, L), forcings[0][0], applied,
                         self.settings_, method=self.integrator, settle=False)
        return result.position.reshape(n, L, D).transpose(1, 0, 2)

    def precompute_forcing(self, negative_weights, duration=None, n_points=None):
        """Compute the forcing of several lambdas in one batch and cache it; return self.

        What :meth:`generate_positions` (and :meth:`generate`) would compute on first use of
        each lambda at this duration and number of points (the forcing depends on neither
        start nor goal), done ahead: a plan service that installs a new model fills its
        guard's grid once (~1 ms for 57 lambdas), so that the first request's line search
        costs its rollouts only. The cached arrays are the ones a first use would compute,
        to the bit.

        Parameters
        ----------
        negative_weights : array-like of float, shape (n_lambdas,)
            Each >= 0 (beyond ``max_negative_weight`` the lambda path extrapolates).
        duration : float or None, default=None
            Seconds; None means ``duration_``.
        n_points : int or None, default=None
            None means ``n_points``.
        """
        if not hasattr(self, "path_"):
            raise NotFittedError("This PNDMP instance is not fitted yet; call 'fit' before "
                                 "using 'precompute_forcing'.")
        T = self.duration_ if duration is None else check_scalar(
            duration, "duration", low=0.0, low_closed=False)
        n = self.n_points if n_points is None else check_scalar(
            n_points, "n_points", kind=numbers.Integral, low=2)
        lams = np.atleast_1d(np.asarray(negative_weights, dtype=float))
        if lams.ndim != 1:
            raise ValueError(f"negative_weights must be 1-D, got shape {lams.shape}.")
        lams = [float(check_scalar(float(lam), "negative_weight", low=0.0)) for lam in lams]
        if lams:
            self._forcing_many(lams, float(T), int(n), covariance=False)
        return self

    def generate(self, start, goal, duration=None, n_points=None, negative_weight=None,
                 settle=None, *, start_orientation=None, goal_orientation=None):
        """Generate a trajectory from ``start`` to ``goal``.

        Parameters
        ----------
        start, goal : array-like of shape (n_dims,)
            Start and goal positions.
        duration : float or None, default=None
            Duration in seconds; None means ``duration_`` (mean of the positives).
        n_points : int or None, default=None
            Number of time steps; None means ``n_points``.
        negative_weight : float or None, default=None
            lambda* at request time, in [0, max_negative_weight]; None means
            ``negative_weight``. Values off the trained grid go through the lambda path
            (log-Euclidean interpolation, linear extrapolation beyond its top).
        settle : bool, float or None, default=None
            Overrides the ``settle`` hyperparameter for this call.
        start_orientation, goal_orientation : array-like of shape (4,), optional
            Start and goal (the attractor) of the orientation, unit quaternions in ROS order
            (x, y, z, w); default the demonstrations' mean start and goal
            (``orientation_.start_``, ``orientation_.goal_``). Only for a model with
            :attr:`orientation_`.

        Returns
        -------
        Trajectory
            With ``orientation`` (n_steps, 4) and ``angular_velocity`` (n_steps, 3) when the
            model learned orientation (on the same times, settling tail included; the
            positions are the same as without), else None there.
        """
        start, goal, T, n = self._request(start, goal, duration, n_points)
        orientation = getattr(self, "orientation_", None)
        if orientation is None and (start_orientation is not None
                                    or goal_orientation is not None):
            raise ValueError("start_orientation and goal_orientation need a model fitted with "
                             "orientations, got a model without.")
        if start_orientation is not None:
            start_orientation = check_quaternions(start_orientation, "start_orientation", ndim=1)
        if goal_orientation is not None:
            goal_orientation = check_quaternions(goal_orientation, "goal_orientation", ndim=1)
        lam = self.negative_weight if negative_weight is None else negative_weight
        lam = float(check_scalar(lam, "negative_weight", low=0.0))
        settings = self.settings_
        t, applied, force_cov = self._forcing(lam, T, n)
        if np.any(self.scaled_dims_):
            amplitude = amplitude_factors(start, goal, self.scaled_dims_)
            applied = applied * amplitude
            force_cov = force_cov * np.outer(amplitude, amplitude)
        settle = self.settle if settle is None else settle
        result = rollout(start, goal, t, applied, settings, method=self.integrator,
                         settle=settle)
        n_extra = len(result.t) - len(t)
        if n_extra:
            # past x = 1 the forcing f stays at its last value (see rollout): so does its
            # covariance
            force_cov = np.concatenate([force_cov, np.repeat(force_cov[-1:], n_extra, 0)])
        elif not force_cov.flags.writeable:
            force_cov = force_cov.copy()            # the cached array stays the cache's
        turn = None
        if orientation is not None:
            turn = orientation.generate(result.t, start_orientation, goal_orientation,
                                        duration=float(T),
                                        method=_ORIENTATION_METHODS[self.integrator])
        return Trajectory(
            t=result.t, position=result.position, velocity=result.velocity,
            acceleration=result.acceleration, force_covariance=force_cov,
            start=start, goal=goal, negative_weight=lam, end_index=int(result.end_index),
            orientation=None if turn is None else turn.orientation,
            angular_velocity=None if turn is None else turn.angular_velocity,
        )

    # ------------------------------------------------------------------ model files
    def to_dict(self):
        """The fitted model as a JSON-able dict (see :mod:`pndmp_core.model_io`)."""
        from .model_io import model_to_dict

        return model_to_dict(self)

    @classmethod
    def from_dict(cls, d):
        """Rebuild a fitted model from :meth:`to_dict` output."""
        from .model_io import model_from_dict

        return model_from_dict(cls, d)

    def save(self, path):
        """Write the model file (versioned JSON, atomic write)."""
        from .model_io import save_model

        save_model(self, path)

    @classmethod
    def load(cls, path):
        """Read a model file written by :meth:`save`."""
        from .model_io import load_model

        return load_model(cls, path)

    @classmethod
    def from_state(cls, hyperparameters, *, settings, scaled_dims, n_dims, duration, path,
                   positive_samples, negative_samples, positive_paths, orientation=None):
        """Build a fitted model from its learned state (what a model file stores).

        Parameters
        ----------
        hyperparameters : dict
            Constructor arguments (:meth:`get_params`).
        settings : DMPSettings
        scaled_dims : array-like of bool, shape (n_dims,)
        n_dims : int
        duration : float
            Duration of the demonstrations, in seconds.
        path : LambdaPath
        positive_samples, negative_samples : list of ndarray of shape (n_points, 1 + n_dims)
            Force samples ``[s, target]`` per demonstration.
        positive_paths : list of ndarray of shape (n_points, n_dims)
        orientation : OrientationGMR or None, default=None
            The fitted orientation primitive, if the model has one.

        Returns
        -------
        PNDMP
        """
        model = cls(**hyperparameters)
        model.settings_ = settings
        model.scaled_dims_ = np.asarray(scaled_dims, dtype=bool)
        model.n_dims_ = int(n_dims)
        model.duration_ = float(duration)
        model.path_ = path
        model.positive_samples_ = list(positive_samples)
        model.negative_samples_ = list(negative_samples)
        model.positive_paths_ = list(positive_paths)
        model.orientation_ = orientation
        model.fits_ = []
        model.mixture_ = None
        model._conditioners = {}
        model._forcings = {}
        return model

    def force_samples(self, demonstrations, *, dt=None):
        """Force samples of demonstrations under this fitted model's DMP settings.

        Parameters
        ----------
        demonstrations : sequence of demonstrations (any form :meth:`fit` takes)
        dt : float or None
            Sample period in seconds for demonstrations given as bare position arrays.

        Returns
        -------
        list of ndarray of shape (n_points, 1 + n_dims)
            ``[s, target]`` per demonstration, exactly as :meth:`fit` builds them.
        """
        check_is_fitted(self, "path_")
        demonstrations = [split_orientation(d, f"demonstrations[{i}]")[0]
                          for i, d in enumerate(demonstrations)]
        demos, _ = self._demonstrations(demonstrations, "demonstrations", dt, self.n_dims_)
        return self._force_samples(demos)

    def __repr__(self):
        return f"PNDMP(n_components={self.n_components}, negative_weight={self.negative_weight})"
