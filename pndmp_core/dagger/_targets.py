"""Target negatives of the converging DAgger loop (docs/method.md, section 7.4).

A failure region is a span of waypoint indices where rollouts hit the obstacle (contacts'
index span +- ``window``); overlapping regions are merged. Each region keeps a target offset
``G`` (n, D) that the plan should have from ``p0``, the plan at lambda = 0 (constant while no
positive is added). On a failure in the region ``G <- G - gain E``, ``E`` the displacement of
the informative negative of the current plan (integral update); the negative that asks for
``G`` is ``p0 - G / c`` (position domain) or the DMP response of a one-signed force bump
scaled to ``-G[deepest] / c`` at the deepest contact (force domain). All regions' offsets go
into ONE negative path, which replaces the previous one in the model's training set: a second
negative equal to ``p0`` outside its own window would halve every other region's push.
"""
from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from ..dmp import rollout
from ..validation import check_array, check_option, check_scalar
from ._negatives import informative_negative

__all__ = ["FailureRegion", "TargetNegatives", "bump_response", "force_bump",
           "project_normals", "response_coefficient", "response_efficiency",
           "target_negatives_for"]


def _raised_cosine(u):
    u = np.clip(u, 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * u))


def project_normals(path, contacts, *, return_norms=False):
    """Contact normals with their component along the path removed, then normalised.

    Parameters
    ----------
    path : array-like of shape (n, n_dims)
        The path the contacts belong to (their ``index`` is into it).
    contacts : sequence of Contact

    Returns
    -------
    normals : ndarray of shape (n_contacts, n_dims)
        Unit vectors across the path (from the robot into the obstacle); a normal that is
        along the path (head-on, nothing across) is returned as zeros.
    norms : ndarray of shape (n_contacts,)
        With ``return_norms``: the length of each unit normal's across part, in [0, 1].
    """
    path = check_array(path, "path", ndim=2, min_rows=2)
    index = np.array([int(c.index) for c in contacts], dtype=int)
    normals = np.array([np.asarray(c.normal, dtype=float) for c in contacts], dtype=float)
    if normals.size == 0:
        empty = normals.reshape(0, path.shape[1])
        return (empty, np.zeros(0)) if return_norms else empty
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    tangent = np.gradient(path, axis=0)[index]
    tn = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = np.divide(tangent, tn, out=np.zeros_like(tangent), where=tn > 0)
    across = normals - np.sum(normals * tangent, axis=1, keepdims=True) * tangent
    an = np.linalg.norm(across, axis=1, keepdims=True)
    unit = np.divide(across, an, out=np.zeros_like(across), where=an > 1e-9)
    return (unit, an[:, 0]) if return_norms else unit


def force_bump(n, lo, hi, ramp, lag=0):
    """One-signed bump (n,): 1 on ``[lo - lag, hi - lag]``, raised-cosine ramps of ``ramp``."""
    i = np.arange(n, dtype=float)
    a, b = lo - lag, hi - lag
    outside = np.maximum(a - i, 0.0) + np.maximum(i - b, 0.0)
    return _raised_cosine(outside / float(ramp))


def bump_response(times, bump, settings, method="foh"):
    """The DMP's exact response (n,) to the applied forcing ``bump`` alone.

    Zero start and goal, zero initial velocity, the transformation system of ``settings``
    integrated with ``method`` (the model's own integrator) on ``times``.
    """
    res = rollout(np.zeros(1), np.zeros(1), times, np.asarray(bump, float)[:, None], settings,
                  method=method, settle=False)
    return res.position[:, 0]


def response_efficiency(times, settings, lo, hi, ramp, method="foh"):
    """Lag (samples) and response of the bump over ``[lo, hi]``, found in two passes.

    Pass 1 takes the unshifted bump's response peak; pass 2 shifts the bump earlier by that
    lag and corrects it by the remaining offset, so the response peaks at the span's centre.

    Returns
    -------
    lag : int
    bump : ndarray of shape (n,)
    response : ndarray of shape (n,)
    """
    n = len(times)
    centre = 0.5 * (lo + hi)
    lag = 0
    for _ in range(2):
        bump = force_bump(n, lo, hi, ramp, lag)
        r = bump_response(times, bump, settings, method)
        lag = int(max(0, min(lo, lag + round(int(np.argmax(r)) - centre))))
    bump = force_bump(n, lo, hi, ramp, lag)
    return lag, bump, bump_response(times, bump, settings, method)


@dataclass
class FailureRegion:
    """One failure region: index span, target offset, away direction, contacts.

    Attributes
    ----------
    lo, hi : int
        Contacts' index span (the window is ``[lo - window, hi + window]``).
    target : ndarray of shape (n, n_dims)
        ``G``: the offset the plan should have from ``p0``.
    direction : ndarray of shape (n_dims,)
        Unit vector from the robot into the obstacle, fixed at the region's first failure
        (the sum of the contacts' depth times their normals' across-path part, normalised).
    deepest : int
        Index of the deepest contact of the latest failure.
    n_failures : int
    blind : bool
        No contact of the region's failures so far had a normal that says which side of the
        path the obstacle is on (its across-path part under ``side_across``): the direction
        is a guess (the across parts' sum), reversed at each further such failure.
    flips : int
        How many times the guessed direction was reversed (or set by the first contacts
        that said the side).
    sweep : float
        A blind region's reach on its current side: twice the farthest the last blind plan
        got from ``p0`` on the other side (position units; 0 before the first reversal). The
        target is at least this long, and the region's stored contacts ask for it.
    """

    lo: int
    hi: int
    target: np.ndarray
    direction: np.ndarray
    deepest: int
    n_failures: int = 1
    history: list = field(default_factory=list)
    blind: bool = False
    flips: int = 0
    sweep: float = 0.0


class TargetNegatives:
    """The state of the target-negative loop for one task (one ``p0``).

    Parameters
    ----------
    p0 : array-like of shape (n, n_dims)
        The plan at lambda = 0 (up to x = 1).
    times : array-like of shape (n,)
        Its times, seconds.
    settings : DMPSettings
        The model's DMP settings (for the force-domain response).
    c : float, default=1.0
        Response coefficient of the signed mean, ``min(t / (1 - t), (1 - rho) / rho)``.
    push : float, default=1.2
        Informative displacement as a fraction of the clearance deficit.
    gain : float, default=0.6
        Integral gain: ``G <- G - gain E``.
    window : int, default=30
        Half-width (samples) of the informative displacement and of a region's window.
    ramp : int, default=15
        Ramp (samples) of the force bump.
    domain : {"force", "position"}, default="force"
    direction : {"fixed", "per_failure"}, default="fixed"
        "fixed": a region's away direction is set by its first failure and kept (later
        failures add ``gain push deficit`` along it); "per_failure": ``E`` from each
        failure's own projected normals (the first measurements; method 7.4).
    method : str, default="foh"
        The model's integrator.
    side_across : float, default=0.0
        ``direction="fixed"``: a contact says which side the obstacle is on when its unit
        normal's part across the path is at least this long; the direction comes from those
        contacts (depth times across part). A region none of whose contacts does (a path
        through a box, every normal the nearest side face's, along the motion) is *blind*:
        its direction is the sum of the across parts (which the path's curvature sets, not
        the obstacle), reversed, with its target, at every further blind failure, the reach
        doubling each time (``FailureRegion.sweep``: the plan sweeps both sides, twice as far
        as it got on the other), and set by the first contacts that say the side. 0: every
        contact says it (the rule of before).
    """

    def __init__(self, p0, times, settings, *, c=1.0, push=1.2, gain=0.6, window=30, ramp=15,
                 domain="force", direction="fixed", method="foh", side_across=0.0):
        self.p0 = check_array(p0, "p0", ndim=2, min_rows=2)
        self.times = np.asarray(times, float)
        if self.times.shape != (self.p0.shape[0],):
            raise ValueError(f"times must have shape ({self.p0.shape[0]},), got "
                             f"{self.times.shape}.")
        self.settings = settings
        self.c = check_scalar(c, "c", low=0.0, low_closed=False)
        self.push = check_scalar(push, "push", low=0.0, low_closed=False)
        self.gain = check_scalar(gain, "gain", low=0.0, low_closed=False)
        self.window = check_scalar(window, "window", kind=numbers.Integral, low=1)
        self.ramp = check_scalar(ramp, "ramp", kind=numbers.Integral, low=1)
        self.domain = check_option(domain, "domain", ("force", "position"))
        self.direction = check_option(direction, "direction", ("fixed", "per_failure"))
        self.method = method
        self.side_across = check_scalar(side_across, "side_across", low=0.0, high=1.0)
        self.regions = []

    # ------------------------------------------------------------------ updates
    def _region_of(self, lo, hi):
        """Merge every region whose window overlaps ``[lo, hi]``'s window; return it or None."""
        w = self.window
        hit = [r for r in self.regions if lo - w <= r.hi + w and r.lo - w <= hi + w]
        if not hit:
            return None
        for r in hit:
            self.regions.remove(r)
        merged = hit[0]
        for r in hit[1:]:
            merged.lo, merged.hi = min(merged.lo, r.lo), max(merged.hi, r.hi)
            merged.target = merged.target + r.target
            merged.n_failures += r.n_failures
        self.regions.append(merged)
        return merged

    def add_failure(self, plan, contacts, deficit=None):
        """Update the regions with a failed rollout of ``plan``; returns the touched regions.

        Parameters
        ----------
        plan : array-like of shape (n, n_dims)
            The plan that failed (same length as ``p0``).
        contacts : sequence of Contact
            Its contacts (indices into ``plan``, normals from the robot into the obstacle).
        deficit : float, optional
            The measured clearance deficit (> 0); the contacts' depths are scaled so that the
            deepest equals it. None: the depths as given.
        """
        plan = check_array(plan, "plan", ndim=2)
        if plan.shape != self.p0.shape:
            raise ValueError(f"plan must have shape {self.p0.shape}, got {plan.shape}.")
        contacts = [c for c in contacts if 0 <= int(c.index) < len(plan)]
        if not contacts:
            raise ValueError("contacts must not be empty, got 0 contacts in the plan's range.")
        depth = np.array([float(c.depth) for c in contacts])
        if deficit is not None and np.isfinite(deficit) and deficit > 0 and depth.max() > 0:
            depth = depth * (float(deficit) / depth.max())
        index = np.array([int(c.index) for c in contacts])
        # across parts, not renormalised: a normal almost along the path (a penetration
        # solver's exit direction through a box) says little about the side to move to
        unit, across = project_normals(plan, contacts, return_norms=True)
        normals = unit * across[:, None]
        # clusters of contacts: gaps wider than two windows start a new cluster
        order = np.argsort(index)
        clusters, cur = [], [order[0]]
        for a, b in zip(order[:-1], order[1:]):
            if index[b] - index[a] > 2 * self.window:
                clusters.append(cur)
                cur = []
            cur.append(b)
        clusters.append(cur)
        touched = []
        for members in clusters:
            members = np.asarray(members)
            lo, hi = int(index[members].min()), int(index[members].max())
            d = depth[members]
            deepest = int(index[members][np.argmax(d)])
            says = across[members] >= self.side_across
            blind = not np.any(says)
            use = members if blind else members[says]
            wn = (depth[use][:, None] * normals[use]).sum(axis=0)
            region = self._region_of(lo, hi)
            if region is None:
                norm = np.linalg.norm(wn)
                if norm <= 1e-12:      # every normal head-on: fall back to the raw ones
                    wn = (d[:, None] * np.array([np.asarray(contacts[m].normal, float)
                                                 for m in members])).sum(axis=0)
                    norm = np.linalg.norm(wn)
                region = FailureRegion(lo=lo, hi=hi, target=np.zeros_like(self.p0),
                                       direction=wn / norm, deepest=deepest, n_failures=0,
                                       blind=blind)
                self.regions.append(region)
            elif region.blind and self.direction == "fixed":
                if blind:                      # still no side: try the other one, twice as far
                    idx = index[members]
                    reached = float(np.max((plan[idx] - self.p0[idx]) @ -region.direction))
                    region.sweep = 2.0 * max(reached, region.sweep, 0.0)
                    self._redirect(region, -region.direction)
                    g = float(np.linalg.norm(region.target[region.deepest]))
                    if g > 1e-12 and g < region.sweep:
                        region.target = region.target * (region.sweep / g)
                elif np.linalg.norm(wn) > 1e-12:    # the first contacts that say the side
                    region.blind = False
                    self._redirect(region, wn / np.linalg.norm(wn))
            region.lo, region.hi = min(region.lo, lo), max(region.hi, hi)
            region.deepest = deepest
            region.n_failures += 1
            E = self._displacement(plan, [contacts[m] for m in members], d, region)
            region.target = region.target - self.gain * E
            if self.domain == "force":
                region.target = -self.c * self._force_offset(region)
            region.history.append(float(np.max(d)))
            touched.append(region)
        return touched

    @staticmethod
    def _redirect(region, direction):
        """Point a blind region (and its target, same magnitude) along ``direction``."""
        if float(direction @ region.direction) < 1 - 1e-12:
            region.flips += 1
        region.target = np.outer(region.target @ region.direction, direction)
        region.direction = np.asarray(direction, float)

    def _displacement(self, plan, contacts, depth, region):
        """E (n, D): the informative negative's displacement for this region's contacts."""
        if self.direction == "fixed":
            i = np.arange(len(plan))[:, None]
            idx = np.array([c.index for c in contacts], float)[None, :]
            w = _raised_cosine(np.abs(i - idx) / float(self.window))
            envelope = 1.0 - np.prod(1.0 - w, axis=1)
            return self.push * float(np.max(depth)) * envelope[:, None] * region.direction
        from ._types import Contact
        scaled = [Contact(c.index, c.point, c.normal, float(d)) for c, d in zip(contacts, depth)]
        return informative_negative(plan, scaled, push=self.push, window=self.window,
                                    perpendicular=True) - plan

    def _force_offset(self, region):
        """Negative's offset from p0 (n, D): the bump response scaled to -G[deepest] / c."""
        _, _, r = response_efficiency(self.times, self.settings, region.lo, region.hi,
                                      self.ramp, self.method)
        peak = r[region.deepest]
        if peak <= 1e-12 * max(1.0, float(np.max(np.abs(r)))):
            peak = float(np.max(r))
        return np.outer(r / peak, -region.target[region.deepest] / self.c)

    # ------------------------------------------------------------------ outputs
    def offset(self):
        """The negative's offset from ``p0``, ``-sum_regions G / c`` (n, D)."""
        total = np.zeros_like(self.p0)
        for r in self.regions:
            total -= r.target / self.c
        return total

    def negative(self):
        """The one negative path (n, D) that asks for every region's target."""
        return self.p0 + self.offset()

    def windows(self, half_width=None):
        """Boolean mask (n,): samples within ``half_width`` (default ``window``) of a region."""
        w = self.window if half_width is None else int(half_width)
        mask = np.zeros(len(self.p0), dtype=bool)
        for r in self.regions:
            mask[max(0, r.lo - w): r.hi + w + 1] = True
        return mask


def response_coefficient(model):
    """``c = min(t / (1 - t), (1 - rho) / rho)`` of a model's signed mean (docs/method.md, 7.4).

    ``t`` is the model's training ``negative_weight`` (0.5 when it has none or it is 0) and
    ``rho`` its ``mass_floor`` (no cap when it has none).
    """
    t = float(getattr(model, "negative_weight", 0.5) or 0.5)
    c = t / (1.0 - t) if t < 1 else np.inf
    rho = getattr(model, "mass_floor", None)
    if rho is not None and 0 < rho < 1:
        c = min(c, (1.0 - rho) / rho)
    return float(c)


def target_negatives_for(model, start, goal, *, duration=None, n_points=None, **kwargs):
    """A :class:`TargetNegatives` whose ``p0`` is ``model``'s lambda = 0 plan of a task.

    Parameters
    ----------
    model : PNDMP
        Fitted; its lambda = 0 plan (up to x = 1, no settling tail), DMP settings,
        integrator and :func:`response_coefficient` are used.
    start, goal : array-like of shape (n_dims,)
    duration, n_points : optional
        Passed to ``model.generate`` (the plans' own duration and number of points).
    **kwargs
        Other :class:`TargetNegatives` parameters (push, gain, window, ramp, domain,
        direction).
    """
    traj = model.generate(np.asarray(start, float), np.asarray(goal, float), duration=duration,
                          n_points=n_points, negative_weight=0.0, settle=False)
    return TargetNegatives(np.asarray(traj.position, float), np.asarray(traj.t, float),
                           model.settings_, c=response_coefficient(model),
                           method=getattr(model, "integrator", "foh"), **kwargs)
