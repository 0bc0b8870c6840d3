"""The DAgger loop (docs/method.md, section 7): execute, record, stop; the strategies learn."""
from __future__ import annotations

import logging
import numbers
import time

import numpy as np

from ..demonstration import demo_positions, resample_path
from ..validation import check_array, check_option, check_scalar
from ._settings import settings_from_legacy
from ._strategies import InformativeStrategy, Run, TargetStrategy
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


def _apply_model_settings(model, settings):
    """Set the loop's model parameters (``settings.model_params()``); returns what changed."""
    get = getattr(model, "get_params", None)
    if get is None:
        return {}
    params = get()
    changes = {k: (params[k], v) for k, v in settings.model_params().items()
               if k in params and params[k] != v}
    if changes:
        model.set_params(**{k: new for k, (_, new) in changes.items()})
        logger.info("dagger: the target loop refits with %s (TargetLoopSettings)",
                    ", ".join(f"{k}={new!r} (was {old!r})" for k, (old, new) in changes.items()))
    return changes


def dagger(model, start, goal, executor, *, settings=None, duration=None, max_iter=8,
           negative_weight=None, shape_bound=None, lambda_step=None, lambda_max=None,
           positives_for_shape=None, n_points=None, negative=None, progress=None, **legacy):
    """Run the DAgger loop of docs/method.md, section 7, on a fitted PNDMP model.

    Every iteration: generate a trajectory for (``start``, ``goal``), execute it, record
    success, first contact, minimum clearance, RMSE to the nearest positive demonstration and
    wall time; stop on success; otherwise the mode's strategy builds a negative from the
    failure (cut at ``trajectory.end_index``, x = 1: a settling tail is executed but not
    learned; with the trajectory's own times and planned start and goal), refits,
    warm-started, and picks the next query lambda (:mod:`pndmp_core.dagger._strategies`).

    ``negative="target"`` (the default for PNDMP) is the converging loop (method 7.4): the
    lambda = 0 plan ``p0`` is the reference; each failure region keeps a target offset ``G``
    updated by the integral rule; the negative asks for every region's ``G`` (a force bump's
    DMP response) and REPLACES the previous one; with ``settings.guard`` the next query
    lambda comes from a line search against every contact kept as a constraint, with a shape
    bound relative to ``p0`` outside the failure windows (:func:`guard_line_search`). Before
    its first refit the loop sets the model parameters of ``settings.model_params()``
    (``trust_region=None`` by default: the loop was measured without one) and logs it; the
    result's ``model_changes`` lists them. "informative" adds the executor's informative
    negative (or :func:`informative_negative` of the contacts) each failure; "executed" adds
    the executed path extended by the plan.

    Parameters
    ----------
    model : PNDMP
        A fitted model; it is refitted in place and returned in the result.
    start, goal : array-like of shape (n_dims,)
        The task.
    executor : Executor
    settings : TargetLoopSettings, optional
        The target loop's settings (its defaults when None).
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
    **legacy
        The keywords of before :class:`TargetLoopSettings` (``push``, ``integral_gain``,
        ``window``, ``ramp``, ``shape_bound_fraction``, ``lambda_grid``, ``search_range``,
        ``target_domain``, ``direction``, ``need_factor``, ``guard``, ``shape_window``,
        ``shape_relax``, ``deficit_floor``) still work: each sets its field of ``settings``
        (``LEGACY_KEYWORDS``), with a ``DeprecationWarning``.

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
    settings = settings_from_legacy(settings, legacy)
    if shape_bound is not None and positives_for_shape is None:
        raise ValueError("positives_for_shape must be given when shape_bound is set, got None.")
    positives = list(positives_for_shape) if positives_for_shape is not None else []
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    changes = {}
    if negative == "target":
        _check_replace(model)
        changes = _apply_model_settings(model, settings)
        strategy = TargetStrategy(settings, negative_weight)
    else:
        strategy = InformativeStrategy(negative, negative_weight, lambda_step, lambda_max)
    run = Run(model, start, goal, duration, n_points, positives)
    records, negatives = [], []
    status = "max_iter"
    chosen = None          # the guard's search that chose this iteration's lambda
    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        traj = strategy.plan(run)
        plan = np.asarray(traj.position, dtype=float)
        # samples past x = 1 (a settling tail, ``Trajectory.end_index``) are executed but not
        # part of the shape: the negative is extracted over the plan's own duration
        end = int(getattr(traj, "end_index", -1))
        end = len(plan) if end < 0 else end + 1
        outcome = executor.execute(traj)
        rmse = shape_rmse(plan[:end], positives) if positives else float("nan")
        shape_ok = shape_bound is None or rmse <= shape_bound
        done = outcome.success or not shape_ok or it == max_iter
        shape_p0 = strategy.shape_to_p0(plan[:end])
        refit_time, refit_cpu, search = 0.0, 0.0, None
        if not done:
            t_refit, c_refit = time.perf_counter(), time.process_time()
            neg, search = strategy.learn(run, traj, plan, outcome)
            negatives.append(neg)
            refit_time = time.perf_counter() - t_refit
            refit_cpu = time.process_time() - c_refit
        used = getattr(traj, "negative_weight", None)
        if used is None:
            used = strategy.query if strategy.query is not None else getattr(
                model, "negative_weight", None)
        used = None if used is None else float(used)
        record = IterationRecord(
            iteration=it, success=bool(outcome.success), first_contact=outcome.first_contact,
            min_clearance=float(outcome.min_clearance), shape_rmse=rmse,
            wall_time=time.perf_counter() - t0, trajectory=traj,
            negative_weight=strategy.reported_lambda(used),
            outcome=outcome, query_lambda=used, shape_to_p0=shape_p0,
            refit_time=refit_time, refit_cpu_time=refit_cpu, line_search=search,
            n_regions=strategy.n_regions, **strategy.choice(chosen, it == 1))
        chosen = search
        records.append(record)
        logger.info("dagger iteration %d: success=%s min_clearance=%.4g shape_rmse=%.4g "
                    "lambda=%s", it, outcome.success, outcome.min_clearance, rmse, used)
        if progress is not None:
            progress(record)
        if not shape_ok:
            status = "failed_shape"
            break
        if outcome.success:
            status = "success"
            break
    return DaggerResult(success=status == "success", n_iter=len(records), status=status,
                        iterations=records, model=model, negatives=negatives,
                        targets=strategy.targets, model_changes=changes)
