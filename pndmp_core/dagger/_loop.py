"""The DAgger loop with PNDMP and its shape guard (docs/method.md, section 7)."""
from __future__ import annotations

import logging
import numbers
import time

import numpy as np

from ..demonstration import demo_positions, resample_path
from ..validation import check_array, check_option, check_scalar
from ._guard import Constraints, default_lambda_grid, demos_spread, lambda_line_search
from ._negatives import informative_negative
from ._targets import TargetNegatives, response_coefficient
from ._types import DaggerResult, IterationRecord

logger = logging.getLogger("pndmp_core.dagger")


# --------------------------------------------------------------------------- shape guard

def shape_rmse(path, positives):
    """RMSE from ``path`` to the nearest positive demonstration.

    Both are resampled to the same number of points uniformly in normalised time (linear
    interpolation), so demonstrations of different lengths compare; no alignment of start or
    goal is made (a request with a new start/goal carries that offset into the RMSE).

    Parameters
    ----------
    path : array-like of shape (n, n_dims)
    positives : sequence of demos, each (M, n_dims) or (times (M,), positions (M, n_dims))

    Returns
    -------
    float
        ``min_p sqrt(mean_i ||path_i - p_i||^2)``, position units; ``nan`` without positives.
    """
    path = check_array(path, "path", ndim=2, min_rows=2)
    best = np.inf
    for demo in positives:
        pos = resample_path(demo_positions(demo), path.shape[0])
        best = min(best, float(np.sqrt(np.mean(np.sum((path - pos) ** 2, axis=1)))))
    return float("nan") if best == np.inf else best


# --------------------------------------------------------------------------- the loop

def _motion(traj, plan):
    """The plan up to x = 1 (``Trajectory.end_index``), without its settling tail."""
    end = int(getattr(traj, "end_index", -1))
    return plan if end < 0 else plan[:end + 1]


def _max_depth(contacts):
    return max((float(c.depth) for c in contacts), default=0.0)


def _supports_replace(model):
    import inspect
    try:
        return "replace_negatives" in inspect.signature(model.partial_fit).parameters
    except (TypeError, ValueError, AttributeError):
        return False


def _check_replace(model):
    if not _supports_replace(model):
        raise TypeError(
            f"negative='target' needs a model whose partial_fit takes replace_negatives "
            f"(PNDMP), got {type(model).__name__}; use negative='informative'.")


def _trained_top(model):
    path = getattr(model, "path_", None)
    grid = getattr(path, "negative_weights", None)
    if grid is None or len(grid) == 0:
        return float(getattr(model, "negative_weight", 0.0))
    return float(np.max(grid))


def dagger(model, start, goal, executor, *, duration=None, max_iter=8, negative_weight=None,
           shape_bound=None, lambda_step=None, lambda_max=None, positives_for_shape=None,
           n_points=None, negative=None, progress=None, push=1.2, integral_gain=0.6,
           window=30, ramp=60, shape_bound_fraction=0.5, lambda_grid=None,
           search_range="grid", target_domain="force", direction="fixed", need_factor=1.2,
           guard=True, shape_window=None, shape_relax=2, deficit_floor=0.05):
    """Run the DAgger loop of docs/method.md, section 7, on a fitted PNDMP model.

    Every iteration: generate a trajectory for (``start``, ``goal``), execute it, record
    success, first contact, minimum clearance, RMSE to the nearest positive demonstration and
    wall time; stop on success; otherwise build a negative from the failure (cut at
    ``trajectory.end_index``, x = 1: a settling tail is executed but not learned; with the
    trajectory's own times and planned start and goal) and refit, warm-started.

    ``negative="target"`` (the default for PNDMP) is the converging loop (method 7.4): the
    lambda = 0 plan ``p0`` is the reference; each failure region keeps a target offset ``G``
    updated by the integral rule ``G <- G - integral_gain E`` (``E``: the informative
    displacement of the current plan, ``push`` times the clearance deficit along the region's
    away direction, normals projected across the path); the negative asks for every region's
    ``G`` (a force bump's DMP response, ``target_domain="force"``) and REPLACES the previous
    one (``partial_fit(..., replace_negatives=True)``); with ``guard`` the next query lambda
    comes from a line search against every contact kept as a constraint, with the shape bound
    ``shape_bound_fraction`` times the demos' spread on the RMSE to ``p0`` outside the failure
    windows (:func:`~pndmp_core.dagger.lambda_line_search`).
    "informative" adds the executor's informative negative (or :func:`informative_negative`
    of the contacts) each failure; "executed" adds the executed path extended by the plan.

    Parameters
    ----------
    model : PNDMP
        A fitted model; it is refitted in place and returned in the result.
    start, goal : array-like of shape (n_dims,)
        The task.
    executor : Executor
    duration : float, optional
        Duration of the generated trajectories in seconds (None: the model's default).
    max_iter : int, default=8
        Maximum number of executed rollouts.
    negative_weight : float, optional
        Query lambda for ``generate`` (None: the model's training value); with the target
        loop's guard, the first query only.
    shape_bound : float, optional
        Largest accepted RMSE to the nearest positive (position units); the loop ends with
        status "failed_shape" when a trajectory exceeds it. None: no bound (shape reported
        only). Needs ``positives_for_shape``.
    lambda_step, lambda_max : float, optional
        Informative/executed loops only: when the new plan moved less than the previous
        failure's deepest contact, raise the query lambda by ``lambda_step`` up to
        ``lambda_max``. None: never raise.
    positives_for_shape : sequence of demos, optional
        Positive demonstrations for the shape RMSE (and the guard's spread; the model's
        ``positive_paths_`` when None).
    n_points : int, optional
        Number of trajectory points passed to ``generate``.
    negative : {"target", "informative", "executed"} or None, default=None
        None: "target" when the model's ``partial_fit`` takes ``replace_negatives`` (PNDMP),
        else "informative" (e.g. the TLFSD baseline).
    progress : callable, optional
        Called with each :class:`IterationRecord` as it completes.
    push : float, default=1.2
        Target loop: informative displacement as a fraction of the clearance deficit.
    integral_gain : float, default=0.6
        Target loop: gain of the integral update.
    window : int, default=30
        Target loop: half-width (samples) of a failure window.
    ramp : int, default=60
        Target loop, force domain: ramp of the force bump, samples.
    shape_bound_fraction : float, default=0.5
        Guard: bound on the RMSE to ``p0`` outside the failure windows, as a fraction of the
        positives' spread (RMSE about their pointwise mean).
    lambda_grid : array-like, optional
        Guard: candidate query lambdas (default 0-0.2 by 0.01, then to 2.0 by 0.05).
    search_range : {"grid", "trained"}, default="grid"
        Guard: search the whole grid (beyond the trained path's top by extrapolation, up to
        the model's ``max_negative_weight``) or only up to the trained top.
    target_domain : {"force", "position"}, default="force"
        Target negatives as a force bump's response or as ``p0 - G / c``.
    direction : {"fixed", "per_failure"}, default="fixed"
        A region's away direction fixed by its first failure, or each failure's own.
    need_factor : float, default=1.2
        Guard: a constraint's need is its scaled depth times this.
    guard : bool, default=True
        Target loop: choose the query lambda by the line search (False: keep it).
    shape_window : int, optional
        Guard: half-width (samples) around the failure regions excluded from the shape
        bound. None: ``ramp`` in the force domain (the bump's own support), ``window`` in
        the position domain.
    deficit_floor : float, default=0.05
        Target loop: the least clearance deficit a failure is taken to have, as a fraction of
        the positives' spread; the integral update and the constraints' needs use at least
        this. 0: the measured deficit, which shrinks with every failure as a plan creeps up
        to contact, so that a graze can end 1e-6 short of clear after 8 iterations.
    shape_relax : int, default=2
        Guard: when the line search would fall back to lambda = 0 with a constraint unmet,
        the shape bound is doubled at most this many times (0: a fixed bound; see
        :func:`~pndmp_core.dagger.lambda_line_search`).

    Returns
    -------
    DaggerResult
    """
    check_scalar(max_iter, "max_iter", kind=numbers.Integral, low=1)
    check_scalar(shape_bound, "shape_bound", low=0.0, low_closed=False, allow_none=True)
    check_scalar(lambda_step, "lambda_step", low=0.0, low_closed=False, allow_none=True)
    if negative is None:
        negative = "target" if _supports_replace(model) else "informative"
    check_option(negative, "negative", ("target", "informative", "executed"))
    check_option(search_range, "search_range", ("grid", "trained"))
    check_scalar(shape_bound_fraction, "shape_bound_fraction", low=0.0, low_closed=False)
    check_scalar(shape_relax, "shape_relax", kind=numbers.Integral, low=0)
    check_scalar(need_factor, "need_factor", low=0.0, low_closed=False)
    check_scalar(deficit_floor, "deficit_floor", low=0.0)
    if shape_bound is not None and positives_for_shape is None:
        raise ValueError("positives_for_shape must be given when shape_bound is set, got None.")
    positives = list(positives_for_shape) if positives_for_shape is not None else []
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    target = negative == "target"
    if shape_window is None:
        shape_window = ramp if target_domain == "force" else window
    if target:
        _check_replace(model)
        grid = default_lambda_grid() if lambda_grid is None else np.sort(
            check_array(lambda_grid, "lambda_grid", ndim=1))
    query = negative_weight
    records, negatives = [], []
    previous_plan, previous_depth = None, 0.0
    state = constraints = bound = None
    status = "max_iter"

    def _generate(lam):
        return model.generate(start, goal, duration=duration, n_points=n_points,
                              negative_weight=lam)

    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        traj = _generate(query)
        plan = np.asarray(traj.position, dtype=float)
        motion = _motion(traj, plan)        # up to x = 1: settling tails differ in length
        if (not target and lambda_step is not None and previous_plan is not None
                and previous_plan.shape == motion.shape
                and np.max(np.linalg.norm(motion - previous_plan, axis=1)) < previous_depth):
            base = query if query is not None else float(getattr(model, "negative_weight", 0.0))
            new = base + lambda_step
            if lambda_max is not None:
                new = min(new, float(lambda_max))
            if new > base:
                logger.info("dagger: plan moved less than the last depth; lambda %s -> %s",
                            base, new)
                query = new
                traj = _generate(query)
                plan = np.asarray(traj.position, dtype=float)
        # samples past x = 1 (a settling tail, ``Trajectory.end_index``) are executed but not
        # part of the shape: the negative is extracted over the plan's own duration
        end = int(getattr(traj, "end_index", -1))
        end = len(plan) if end < 0 else end + 1
        if target and state is None:
            t_p0 = _generate(0.0)
            p0 = np.asarray(t_p0.position, float)[:end]
            state = TargetNegatives(
                p0, np.asarray(t_p0.t, float)[:end], model.settings_,
                c=response_coefficient(model), push=push, gain=integral_gain, window=window,
                ramp=ramp, domain=target_domain, direction=direction,
                method=getattr(model, "integrator", "foh"))
            constraints = Constraints(p0.shape[1])
            spread = demos_spread(positives if positives else model.positive_paths_, end)
            bound = shape_bound_fraction * spread
            least_deficit = deficit_floor * spread
        outcome = executor.execute(traj)
        rmse = shape_rmse(plan[:end], positives) if positives else float("nan")
        shape_ok = shape_bound is None or rmse <= shape_bound
        done = outcome.success or not shape_ok or it == max_iter
        shape_p0 = float("nan")
        if target:
            mask = ~state.windows(shape_window)
            d = plan[:end] - state.p0
            shape_p0 = (float(np.sqrt(np.mean(np.sum(d[mask] ** 2, axis=1))))
                        if np.any(mask) else 0.0)
        refit_time, refit_cpu, search = 0.0, 0.0, None
        if not done:
            t_refit, c_refit = time.perf_counter(), time.process_time()
            if target and outcome.contacts:
                neg = _target_failure(state, constraints, plan[:end], outcome, need_factor,
                                      least_deficit)
                negatives.append({"times": np.asarray(traj.t, dtype=float)[:end].copy(),
                                  "positions": neg, "start": start, "goal": goal})
                model.partial_fit(negatives=[negatives[-1]], replace_negatives=True)
                if guard:
                    top = (_trained_top(model) if search_range == "trained"
                           else float(getattr(model, "max_negative_weight", grid[-1])))
                    cand = grid[grid <= top + 1e-12]
                    search = lambda_line_search(
                        lambda lam: np.asarray(_generate(lam).position, float)[:end],
                        state.p0, constraints, ~state.windows(shape_window), bound, cand,
                        relax=shape_relax)
                    query = search.negative_weight
            elif not target or not outcome.contacts:
                if target:
                    logger.warning("dagger: a failure without contacts; its executed path is "
                                   "added as a negative")
                if negative == "executed" or (target and not outcome.contacts):
                    neg = plan.copy()
                    neg[: len(outcome.executed_path)] = outcome.executed_path
                elif outcome.negative is not None:
                    neg = np.asarray(outcome.negative, dtype=float)
                elif outcome.contacts:
                    neg = informative_negative(plan, outcome.contacts,
                                               executed=outcome.executed_path)
                else:
                    neg = plan.copy()
                    neg[: len(outcome.executed_path)] = outcome.executed_path
                # the planned goal, not the point where the nominal plan ended (y(x=1) != g)
                negatives.append({"times": np.asarray(traj.t, dtype=float)[:end].copy(),
                                  "positions": neg[:end], "start": start, "goal": goal})
                model.partial_fit(negatives=[negatives[-1]])
            previous_plan, previous_depth = _motion(traj, plan), _max_depth(outcome.contacts)
            refit_time = time.perf_counter() - t_refit
            refit_cpu = time.process_time() - c_refit
        lam_used = getattr(traj, "negative_weight", None)
        if lam_used is None:
            lam_used = query if query is not None else getattr(model, "negative_weight", None)
        lam_used = None if lam_used is None else float(lam_used)
        record = IterationRecord(
            iteration=it, success=bool(outcome.success), first_contact=outcome.first_contact,
            min_clearance=float(outcome.min_clearance), shape_rmse=rmse,
            wall_time=time.perf_counter() - t0, trajectory=traj,
            negative_weight=lam_used if target else query,
            outcome=outcome, query_lambda=lam_used, shape_to_p0=shape_p0,
            refit_time=refit_time, refit_cpu_time=refit_cpu, line_search=search,
            n_regions=len(state.regions) if state is not None else 0)
        records.append(record)
        logger.info("dagger iteration %d: success=%s min_clearance=%.4g shape_rmse=%.4g "
                    "lambda=%s", it, outcome.success, outcome.min_clearance, rmse, lam_used)
        if progress is not None:
            progress(record)
        if not shape_ok:
            status = "failed_shape"
            break
        if outcome.success:
            status = "success"
            break
    return DaggerResult(success=status == "success", n_iter=len(records), status=status,
                        iterations=records, model=model, negatives=negatives, targets=state)


def _target_failure(state, constraints, plan, outcome, need_factor, least_deficit=0.0):
    """Update the target state and the constraints with a failure; return the negative."""
    n = len(plan)
    contacts = [c for c in outcome.contacts if 0 <= int(c.index) < n]
    depth = np.array([float(c.depth) for c in contacts])
    # the measured clearance deficit: -min_clearance plus the executor's safety margin when
    # it reports one (``info["safety_margin"]``: min_clearance is then the raw distance);
    # contact depths can be far larger (a kinematic rollout through a box gets the
    # penetration solver's exit depth), so they are scaled to it
    deficit = float(depth.max())
    if np.isfinite(outcome.min_clearance):
        margin = float((outcome.info or {}).get("safety_margin", 0.0) or 0.0)
        measured = margin - float(outcome.min_clearance)
        if measured > 0:
            deficit = measured
    deficit = max(deficit, least_deficit)
    state.add_failure(plan, contacts, deficit=deficit)
    scale = deficit / depth.max() if depth.max() > 0 else 1.0
    index = np.array([int(c.index) for c in contacts])
    away = np.empty((len(index), plan.shape[1]))
    for k, i in enumerate(index):
        region = next(r for r in state.regions
                      if r.lo - state.window <= i <= r.hi + state.window)
        away[k] = -region.direction
    constraints.add(plan, index, away, need_factor * scale * depth)
    return state.negative()
