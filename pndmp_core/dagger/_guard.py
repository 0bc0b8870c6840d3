"""The shape guard of the target loop: a line search on the query lambda (docs/method.md, 7.5).

Every contact a failure reported is kept as a constraint: its waypoint index, the failed
plan's position there, an away direction (the projected normal reversed) and a need (its
depth scaled so the deepest equals the measured clearance deficit, times ``need_factor``).
After a refit, plans are generated on a lambda grid; a plan is *shape-ok* when its RMSE to
the lambda = 0 plan outside every failure window is at most the bound, *feasible* when it
meets every constraint. The smallest shape-ok feasible lambda is chosen.

Clearance before shape (``widening="clearance"``, the default): when no lambda within the
bound is feasible, the bound widens only as far as the contacts need: of the feasible lambdas
within the widest bound (``bound * growth ** relax``) the one with the least shape is chosen,
and the bound used is its shape; when none is feasible there, the lambda with the largest
smallest slack within it is chosen (the most progress towards clearing). The record says the
bound used and what limited the step: ``"none"`` (feasible within the bound), ``"bound"``
(the bound had to widen, or a bound stopped a lambda with more slack) or ``"response"`` (no
lambda on the grid meets the contacts: the model's response is the limit).
``widening="fallback"`` is the rule of before: the shape-ok lambda with the best slack, the
bound doubling only when that would be lambda = 0 with a constraint unmet
(docs/decisions/dagger.md).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..demonstration import demo_positions, resample_path

__all__ = ["Constraints", "GuardStep", "LineSearchResult", "default_lambda_grid",
           "demos_spread", "guard_line_search", "lambda_line_search", "search_grid"]


def default_lambda_grid():
    """0 to 0.2 by 0.01, then to 2.0 by 0.05 (docs/method.md, 7.5)."""
    return np.unique(np.round(np.r_[np.arange(0.0, 0.2, 0.01), np.arange(0.2, 2.0 + 1e-9, 0.05)],
                              10))


def demos_spread(positives, n):
    """RMSE of the positives about their pointwise mean, each resampled to ``n`` points."""
    paths = np.array([resample_path(demo_positions(d), n) for d in positives])
    mean = paths.mean(axis=0)
    return float(np.sqrt(np.mean(np.sum((paths - mean) ** 2, axis=-1))))


# model -> (its positive_paths_ list, {n: spread}); a refit replaces the list (partial_fit
# builds a new one), which the identity check below notices
_SPREADS = weakref.WeakKeyDictionary()


def _model_spread(model, n):
    """Return :func:`demos_spread` of ``model.positive_paths_`` at ``n``, cached per model."""
    paths = model.positive_paths_
    try:
        held = _SPREADS.get(model)
    except TypeError:                   # not weakly referable: not cached
        return demos_spread(paths, n)
    if held is None or held[0] is not paths:
        held = (paths, {})
        _SPREADS[model] = held
    spread = held[1].get(n)
    if spread is None:
        spread = held[1][n] = demos_spread(paths, n)
    return spread


class Constraints:
    """The contacts kept as constraints: index, reference point, away direction, need."""

    def __init__(self, n_dims):
        self.index = np.zeros(0, dtype=int)
        self.ref = np.zeros((0, n_dims))
        self.away = np.zeros((0, n_dims))
        self.need = np.zeros(0)

    def __len__(self):
        return len(self.index)

    def outside(self, n, half_width):
        """Mask (n,): samples farther than ``half_width`` from every constraint's index."""
        mask = np.ones(int(n), dtype=bool)
        for i in np.unique(self.index):
            mask[max(0, int(i) - int(half_width)): int(i) + int(half_width) + 1] = False
        return mask

    def add(self, plan, index, away, need):
        """Append constraints: ``(plan[index] + P - plan[index]) . away >= need``."""
        index = np.asarray(index, int)
        self.index = np.r_[self.index, index]
        self.ref = np.vstack([self.ref, np.asarray(plan, float)[index]])
        self.away = np.vstack([self.away, np.asarray(away, float)])
        self.need = np.r_[self.need, np.asarray(need, float)]

    def slack(self, path):
        """Slack of ``path``: its move along each away direction minus the need.

        Parameters
        ----------
        path : array-like of shape (n, n_dims) or (n_paths, n, n_dims)
            Positions; a stack of paths is judged path by path.

        Returns
        -------
        ndarray of shape (n_constraints,) or (n_paths, n_constraints)
            Position units.
        """
        path = np.asarray(path, float)
        idx = np.minimum(self.index, path.shape[-2] - 1)
        return np.sum((path[..., idx, :] - self.ref) * self.away, axis=-1) - self.need


@dataclass
class LineSearchResult:
    """What the line search chose and why."""

    negative_weight: float
    feasible: bool
    min_slack: float
    shape_to_p0: float
    n_shape_ok: int
    bound: float
    grid: np.ndarray
    slacks: np.ndarray
    shapes: np.ndarray
    base_bound: Any = None
    limited_by: str = ""


#: lambdas a batched line search generates at once (a block's cold forcings cost ~0.15 ms
#: plus ~0.02 ms a lambda, computed together by PNDMP._forcing_many; a batch's rollout a few
#: microseconds a lambda: bench/ros_plan.py)
SEARCH_BLOCK = 8


def lambda_line_search(generate, p0, constraints, outside, bound, grid, relax=2,
                       exhaustive=False, growth=2.0, widening="clearance", *,
                       generate_many=None, block=SEARCH_BLOCK):
    """Choose the query lambda (see the module docstring).

    Parameters
    ----------
    generate : callable or None
        ``generate(lam)`` -> positions (n, D) up to x = 1. Not used when ``generate_many``
        is given.
    p0 : ndarray of shape (n, D)
        The lambda = 0 plan.
    constraints : Constraints
    outside : ndarray of bool, shape (n,)
        Samples outside every failure window (where the shape is judged).
    bound : float or None
        Largest RMSE to ``p0`` over ``outside``; None: no bound.
    grid : array-like of float
        Candidate lambdas, increasing.
    relax : int, default=2
        The widest bound is ``bound * growth ** relax`` (0: a fixed bound).
    exhaustive : bool, default=False
        Generate a plan for every grid lambda. By default the search stops at the first
        lambda that is shape-ok and feasible: that is the choice either way, and the plans
        beyond it (about half the grid in the 3-D demo) cost a DAgger iteration ~0.1 s.
    growth : float, default=2.0
        Factor of one widening.
    widening : {"clearance", "fallback"}, default="clearance"
        When and how far the bound widens (module docstring).
    generate_many : callable, optional
        ``generate_many(lams)`` -> positions (len(lams), n, D) up to x = 1 of several
        lambdas at once (:meth:`PNDMP.generate_positions`); the grid is then judged in
        blocks of ``block`` lambdas, with the same choice and record as one by one.
    block : int, default=SEARCH_BLOCK
        Lambdas per call of ``generate_many``.

    Returns
    -------
    LineSearchResult
        ``slacks`` and ``shapes`` are NaN for the lambdas after the first shape-ok feasible
        one (not generated, or generated in its block but not reported, so that the record
        does not depend on ``block``); ``n_shape_ok`` counts the reported ones.
    """
    grid = np.asarray(grid, float)
    slacks = np.full(len(grid), np.nan)
    shapes = np.full(len(grid), np.nan)
    if generate_many is None:
        size = 1

        def generate_many(lams):
            return np.asarray(generate(float(lams[0])), float)[None]
    else:
        size = max(1, int(block))
    for lo in range(0, len(grid), size):
        hi = min(lo + size, len(grid))
        slacks[lo:hi], shapes[lo:hi] = _judge(generate_many(grid[lo:hi]), p0, constraints,
                                              outside)
        if exhaustive:
            continue
        ok = (slacks[lo:hi] >= 0) & (True if bound is None else shapes[lo:hi] <= bound)
        if np.any(ok):
            k = lo + int(np.flatnonzero(ok)[0])
            slacks[k + 1:], shapes[k + 1:] = np.nan, np.nan
            n_ok = k + 1 if bound is None else int(np.sum(shapes[:k + 1] <= bound))
            return LineSearchResult(negative_weight=float(grid[k]), feasible=True,
                                    min_slack=float(slacks[k]), shape_to_p0=float(shapes[k]),
                                    n_shape_ok=n_ok, bound=bound, grid=grid,
                                    slacks=slacks, shapes=shapes, base_bound=bound,
                                    limited_by="none")
    if widening == "fallback":
        used = bound
        for attempt in range(int(relax) + 1):
            k, ok, feasible = _choose(slacks, shapes, used)
            if feasible[k] or k != 0 or used is None or attempt == relax:
                break
            used = growth * used
        limited = "none" if feasible[k] and used == bound else (
            "bound" if np.any(slacks >= 0) or used != bound else "response")
    else:
        k, used, limited = _choose_clearance(slacks, shapes, bound, int(relax), growth)
        ok = np.ones(len(shapes), bool) if used is None else shapes <= used
    return LineSearchResult(negative_weight=float(grid[k]), feasible=bool(slacks[k] >= 0),
                            min_slack=float(slacks[k]), shape_to_p0=float(shapes[k]),
                            n_shape_ok=int(np.sum(ok)), bound=used, grid=grid, slacks=slacks,
                            shapes=shapes, base_bound=bound, limited_by=limited)


def _judge(paths, p0, constraints, outside):
    """Return the smallest slacks and shapes (n_paths,) of plans (n_paths, n, D) to ``p0``.

    A stack whose plans do not have ``p0``'s shape gets slack -inf and shape inf.
    """
    paths = np.asarray(paths, float)
    m = len(paths)
    if paths.ndim != 3 or paths.shape[1:] != p0.shape:
        return np.full(m, -np.inf), np.full(m, np.inf)
    d = paths - p0
    shapes = (np.sqrt(np.mean(np.sum(d[:, outside] ** 2, axis=2), axis=1))
              if np.any(outside) else np.zeros(m))
    slacks = (np.min(constraints.slack(paths), axis=1) if len(constraints)
              else np.zeros(m))
    return slacks, shapes


def _choose_clearance(slacks, shapes, bound, widenings, growth):
    """Clearance before shape: ``(index, bound used, what limited the step)``."""
    feasible = slacks >= 0

    def limit(k):
        return "bound" if np.any(feasible) or np.max(slacks) > slacks[k] else "response"

    if bound is None:
        if np.any(feasible):
            return int(np.flatnonzero(feasible)[0]), None, "none"
        return int(np.argmax(slacks)), None, "response"
    cand = np.flatnonzero(feasible & (shapes <= bound))
    if len(cand):             # the smallest lambda that clears within the bound
        return int(cand[0]), bound, "none"
    widest = bound * growth ** widenings
    cand = np.flatnonzero(feasible & (shapes <= widest))
    if len(cand):             # the least shape that clears: the bound widens that far only
        k = int(cand[np.argmin(shapes[cand])])
        return k, max(bound, float(shapes[k])), "none" if shapes[k] <= bound else "bound"
    ok = shapes <= widest
    if not np.any(ok):
        ok = shapes == np.min(shapes)
    cand = np.flatnonzero(ok)
    k = int(cand[np.argmax(slacks[cand])])
    return k, max(bound, float(shapes[k])), limit(k)


def _choose(slacks, shapes, bound):
    """Index of the chosen lambda, the shape-ok mask and the feasible mask under ``bound``."""
    ok = np.ones(len(shapes), bool) if bound is None else shapes <= bound
    if not np.any(ok):
        ok = shapes == np.min(shapes)
    feasible = ok & (slacks >= 0)
    if np.any(feasible):
        k = int(np.flatnonzero(feasible)[0])
    else:
        cand = np.flatnonzero(ok)
        k = int(cand[np.argmax(slacks[cand])])
    return k, ok, feasible


class GuardStep(NamedTuple):
    """What :func:`guard_line_search` chose: ``(negative_weight, trajectory, record)``."""

    negative_weight: float
    trajectory: Any
    record: LineSearchResult


def search_grid(model, settings):
    """Return the guard's candidate lambdas for ``model``: ``settings``' grid up to its top.

    The top is the model's ``max_negative_weight`` (``search_range="grid"``) or the trained
    path's top (``"trained"``).
    """
    grid = settings.grid()
    if settings.search_range == "trained":
        path = getattr(model, "path_", None)
        weights = getattr(path, "negative_weights", None)
        top = (float(np.max(weights)) if weights is not None and len(weights)
               else float(getattr(model, "negative_weight", 0.0)))
    else:
        top = float(getattr(model, "max_negative_weight", grid[-1]))
    return grid[grid <= top + 1e-12]


def guard_line_search(model, start, goal, constraints, settings=None, *, p0=None, outside=None,
                      bound=None, duration=None, n_points=None):
    """Run the shape guard for one request: the query lambda, its plan and the record.

    One call of the line search of docs/method.md, 7.5 (:func:`lambda_line_search`) on
    ``model``'s plans for (``start``, ``goal``) against the stored contacts.

    Parameters
    ----------
    model : PNDMP
        Fitted (its lambda path, ``positive_paths_`` and ``max_negative_weight`` are used).
    start, goal : array-like of shape (n_dims,)
    constraints : Constraints
        The stored contacts (index into the plan up to x = 1, reference point, away
        direction, need).
    settings : TargetLoopSettings, optional
        Bound fraction, shape window, grid, search range, widenings (defaults when None).
    p0 : ndarray of shape (n, n_dims), optional
        The lambda = 0 plan up to x = 1; generated when None.
    outside : ndarray of bool, shape (n,), optional
        Samples where the shape is judged; when None, those farther than the settings' shape
        window from every constraint's index (:meth:`Constraints.outside`).
    bound : float, optional
        Shape bound in position units; when None ``shape_bound_fraction`` times the
        demonstrations' spread (:func:`demos_spread` of ``model.positive_paths_``, cached per
        model and positives).
    duration, n_points : optional
        Passed to ``model.generate``.

    Returns
    -------
    GuardStep
        ``(negative_weight, trajectory, record)``: the chosen lambda, its plan (a
        ``Trajectory``, settling tail included) and the :class:`LineSearchResult`.

    Notes
    -----
    A model with ``generate_positions`` (:class:`PNDMP`) has the grid's plans generated in
    blocks of :data:`SEARCH_BLOCK` lambdas, one rollout each (their positions up to x = 1 are
    those of ``generate`` to the last bit); other models are asked ``generate`` one lambda
    at a time.
    """
    from ._settings import TargetLoopSettings

    settings = TargetLoopSettings() if settings is None else settings
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    plans = {}

    def generate(lam):
        traj = model.generate(start, goal, duration=duration, n_points=n_points,
                              negative_weight=lam)
        plans[lam] = traj
        return traj

    batch = getattr(model, "generate_positions", None)
    if p0 is None:
        if batch is None:
            first = generate(0.0)
            p0 = np.asarray(first.position, float)[:int(first.end_index) + 1]
        else:
            p0 = batch(start, goal, [0.0], duration=duration, n_points=n_points)[0]
    p0 = np.asarray(p0, float)
    n = len(p0)
    if outside is None:
        outside = constraints.outside(n, settings.effective_shape_window)
    if bound is None:
        bound = settings.shape_bound_fraction * _model_spread(model, n)
    steps = getattr(model, "n_points", 0) if n_points is None else n_points
    generate_many = None if batch is None or n > int(steps) else (   # a p0 past x = 1: one by one
        lambda lams: batch(start, goal, lams, duration=duration, n_points=n_points)[:, :n])
    record = lambda_line_search(lambda lam: np.asarray(generate(lam).position, float)[:n], p0,
                                constraints, outside, bound, search_grid(model, settings),
                                relax=settings.max_widenings, growth=settings.bound_growth,
                                widening=settings.widening, generate_many=generate_many)
    lam = record.negative_weight
    traj = plans.get(lam)
    if traj is None:
        traj = generate(lam)
    return GuardStep(lam, traj, record)
