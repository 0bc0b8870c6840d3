"""The negative modes of the DAgger loop, one small strategy each (docs/method.md, 7.1-7.5).

A strategy answers the loop's two questions: which plan to execute next (:meth:`plan`, the
query lambda) and what a failure teaches the model (:meth:`learn`: the negative, the refit,
and for the target loop the next query lambda from the shape guard). The loop itself
(:func:`pndmp_core.dagger.dagger`) only executes, records and stops.

- :class:`InformativeStrategy` (``negative="informative"`` / ``"executed"``): each failure
  adds one negative, the executor's informative one (or :func:`informative_negative` of its
  contacts) or the executed path extended by the plan; the query lambda stays, unless the
  ``lambda_step`` policy raises it when a plan moved less than the last failure's depth.
- :class:`TargetStrategy` (``negative="target"``): one target negative per task relative to
  the lambda = 0 plan ``p0`` (:class:`TargetNegatives`), replacing the previous one; every
  contact kept as a constraint; the next query lambda from :func:`guard_line_search`.
"""
from __future__ import annotations

import logging

import numpy as np

from ._guard import Constraints, demos_spread, guard_line_search
from ._negatives import informative_negative
from ._targets import TargetNegatives, response_coefficient

__all__ = ["InformativeStrategy", "TargetStrategy", "target_failure"]

logger = logging.getLogger("pndmp_core.dagger")


class Run:
    """One task of the loop: the model, the task, and how a plan is generated."""

    def __init__(self, model, start, goal, duration, n_points, positives):
        self.model = model
        self.start = start
        self.goal = goal
        self.duration = duration
        self.n_points = n_points
        self.positives = positives

    def generate(self, lam):
        return self.model.generate(self.start, self.goal, duration=self.duration,
                                   n_points=self.n_points, negative_weight=lam)

    def demo(self, traj, positions, end):
        """A negative as a demonstration mapping: the plan's times, planned start and goal."""
        return {"times": np.asarray(traj.t, dtype=float)[:end].copy(), "positions": positions,
                "start": self.start, "goal": self.goal}


def _motion_end(traj, n):
    """Samples up to x = 1 (``Trajectory.end_index``) of a plan of ``n`` samples."""
    end = int(getattr(traj, "end_index", -1))
    return n if end < 0 else end + 1


def _executed_negative(plan, outcome):
    neg = plan.copy()
    neg[: len(outcome.executed_path)] = outcome.executed_path
    return neg


class InformativeStrategy:
    """``negative="informative"`` or ``"executed"``: one added negative per failure.

    Parameters
    ----------
    kind : {"informative", "executed"}
    query : float or None
        The query lambda (None: the model's own).
    lambda_step, lambda_max : float or None
        Raise the query by ``lambda_step`` (up to ``lambda_max``) when a plan moved less than
        the previous failure's deepest contact.
    """

    targets = None
    n_regions = 0

    def __init__(self, kind, query=None, lambda_step=None, lambda_max=None):
        self.kind = kind
        self.query = query
        self.lambda_step = lambda_step
        self.lambda_max = lambda_max
        self._previous = None          # (motion of the last failed plan, its deepest contact)

    def plan(self, run):
        traj = run.generate(self.query)
        if self.lambda_step is not None and self._previous is not None:
            previous, depth = self._previous
            plan = np.asarray(traj.position, dtype=float)
            motion = plan[:_motion_end(traj, len(plan))]
            if previous.shape == motion.shape and \
                    np.max(np.linalg.norm(motion - previous, axis=1)) < depth:
                base = self.query if self.query is not None else float(
                    getattr(run.model, "negative_weight", 0.0))
                new = base + self.lambda_step
                if self.lambda_max is not None:
                    new = min(new, float(self.lambda_max))
                if new > base:
                    logger.info("dagger: plan moved less than the last depth; lambda %s -> %s",
                                base, new)
                    self.query = new
                    traj = run.generate(self.query)
        return traj

    def shape_to_p0(self, plan):
        return float("nan")

    def choice(self, search, first):
        """Record fields of how this plan's lambda was chosen (none here)."""
        return {}

    def reported_lambda(self, used):
        """``IterationRecord.negative_weight``: the query as asked (None: the model's)."""
        return self.query

    def learn(self, run, traj, plan, outcome):
        """Add the failure's negative and refit; returns ``(negative, None)``."""
        end = _motion_end(traj, len(plan))
        if self.kind == "executed":
            neg = _executed_negative(plan, outcome)
        elif outcome.negative is not None:
            neg = np.asarray(outcome.negative, dtype=float)
        elif outcome.contacts:
            neg = informative_negative(plan, outcome.contacts, executed=outcome.executed_path)
        else:
            neg = _executed_negative(plan, outcome)
        # the planned goal, not the point where the nominal plan ended (y(x=1) != g)
        negative = run.demo(traj, neg[:end], end)
        run.model.partial_fit(negatives=[negative])
        depth = max((float(c.depth) for c in outcome.contacts), default=0.0)
        self._previous = (plan[:end], depth)
        return negative, None


class TargetStrategy:
    """``negative="target"``: the converging loop (method 7.4) with its shape guard (7.5).

    Parameters
    ----------
    settings : TargetLoopSettings
    query : float or None
        The first query lambda (None: the model's own); later ones come from the guard.
    """

    def __init__(self, settings, query=None):
        self.settings = settings
        self.query = query
        self.targets = None
        self.constraints = None
        self.bound = None
        self.least_deficit = 0.0

    @property
    def n_regions(self):
        return 0 if self.targets is None else len(self.targets.regions)

    def _start(self, run, end):
        """The task's reference: ``p0``, its target state, the constraints and the bound."""
        s = self.settings
        t0 = run.generate(0.0)
        p0 = np.asarray(t0.position, float)[:end]
        self.targets = TargetNegatives(
            p0, np.asarray(t0.t, float)[:end], run.model.settings_,
            c=response_coefficient(run.model), method=getattr(run.model, "integrator", "foh"),
            **s.negatives_kwargs())
        self.constraints = Constraints(p0.shape[1])
        spread = demos_spread(run.positives if run.positives else run.model.positive_paths_,
                              end)
        self.bound = s.shape_bound_fraction * spread
        self.least_deficit = s.deficit_floor * spread

    def plan(self, run):
        traj = run.generate(self.query)
        if self.targets is None:
            self._start(run, _motion_end(traj, len(traj.position)))
        return traj

    def outside(self):
        """Samples outside every failure window (where the shape is judged)."""
        return ~self.targets.windows(self.settings.effective_shape_window)

    def shape_to_p0(self, plan):
        """RMSE of ``plan`` (up to x = 1) to ``p0`` outside every failure window."""
        mask = self.outside()
        d = plan - self.targets.p0
        return float(np.sqrt(np.mean(np.sum(d[mask] ** 2, axis=1)))) if np.any(mask) else 0.0

    def reported_lambda(self, used):
        """``IterationRecord.negative_weight``: the lambda the plan was generated with."""
        return used

    def choice(self, search, first):
        """``shape_bound`` and ``limited_by`` of the search that chose this plan's lambda."""
        if search is None:         # the first plan, or a lambda kept (no guard, no contacts)
            return dict(shape_bound=float(self.bound), limited_by="first" if first else "kept")
        return dict(shape_bound=float(search.bound) if search.bound is not None
                    else float("nan"), limited_by=search.limited_by)

    def learn(self, run, traj, plan, outcome):
        """Target negative (replacing the last), refit, guard; ``(negative, search)``."""
        end = _motion_end(traj, len(plan))
        if not any(0 <= int(c.index) < end for c in outcome.contacts):
            # no contact, or contacts only in the settling tail (past x = 1, where no
            # target acts): the executed path is what the failure says
            logger.warning("dagger: a failure without contacts %s; its executed path is "
                           "added as a negative",
                           "within the motion (only in its settling tail)"
                           if outcome.contacts else "")
            negative = run.demo(traj, _executed_negative(plan, outcome)[:end], end)
            run.model.partial_fit(negatives=[negative])
            return negative, None
        neg = target_failure(self.targets, self.constraints, plan[:end], outcome,
                             self.settings.need_factor, self.least_deficit,
                             margin=self.settings.margin)
        negative = run.demo(traj, neg, end)
        run.model.partial_fit(negatives=[negative], replace_negatives=True)
        search = None
        if self.settings.guard:
            step = guard_line_search(run.model, run.start, run.goal, self.constraints,
                                     self.settings, p0=self.targets.p0, outside=self.outside(),
                                     bound=self.bound, duration=run.duration,
                                     n_points=run.n_points)
            search = step.record
            self.query = step.negative_weight
        return negative, search


def target_failure(state, constraints, plan, outcome, need_factor, least_deficit=0.0, *,
                   margin=0.0):
    """Update the target state and the constraints with a failure; return the negative.

    The failure's deficit: ``info["safety_margin"] - min_clearance`` when the executor
    reports a margin and that is positive, else the deepest contact's depth; at least
    ``least_deficit``; plus ``margin``. Contact depths are scaled so that the deepest equals
    it (docs/method.md, 7.4).
    """
    n = len(plan)
    contacts = [c for c in outcome.contacts if 0 <= int(c.index) < n]
    depth = np.array([float(c.depth) for c in contacts])
    # the measured clearance deficit: -min_clearance plus the executor's safety margin when
    # it reports one (``info["safety_margin"]``: min_clearance is then the raw distance);
    # contact depths can be far larger (a kinematic rollout through a box gets the
    # penetration solver's exit depth), so they are scaled to it
    deficit = float(depth.max())
    if np.isfinite(outcome.min_clearance):
        safety = float((outcome.info or {}).get("safety_margin", 0.0) or 0.0)
        measured = safety - float(outcome.min_clearance)
        if measured > 0:
            deficit = measured
    deficit = max(deficit, least_deficit) + float(margin)
    flips = {id(r): r.flips for r in state.regions}
    state.add_failure(plan, contacts, deficit=deficit)
    swept = [r for r in state.regions if r.sweep > 0 and r.flips != flips.get(id(r), 0)]
    scale = deficit / depth.max() if depth.max() > 0 else 1.0
    index = np.array([int(c.index) for c in contacts])
    constraints.add(plan, index, _away(state, index), need_factor * scale * depth)
    # a blind region's direction may have turned: every stored contact follows its region,
    # and one that tries the other side asks for its sweep beyond p0 there
    constraints.away = _away(state, constraints.index)
    for region in swept:
        inside = (constraints.index >= region.lo - state.window) & (
            constraints.index <= region.hi + state.window)
        constraints.ref[inside] = state.p0[constraints.index[inside]]
        constraints.need[inside] = region.sweep
    return state.negative()


def _away(state, index):
    """Away directions (n, D) of the contacts at ``index``: their regions' reversed."""
    away = np.empty((len(index), state.p0.shape[1]))
    for k, i in enumerate(index):
        region = next(r for r in state.regions
                      if r.lo - state.window <= i <= r.hi + state.window)
        away[k] = -region.direction
    return away
