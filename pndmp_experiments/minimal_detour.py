"""The minimal detour: the smallest smooth deformation of a plan that clears an obstacle.

A lower bound for the obstacles benchmark (issue 17, section 2): given the lambda = 0 plan
``p0`` (n, D) at its times, find the offset ``d(t)`` with ``p0 + d`` clear of the obstacle by
the margin that minimises

    J(d) = mean_i |d(t_i)|^2 + w mean_i |d''(t_i)|^2,

``d`` a clamped cubic B-spline of ``K`` control points per dimension over the plan's time
span, the first two and the last two fixed at 0 (so ``d = 0`` and ``d' = 0`` at both ends:
start, goal and timing are kept exactly). ``w = weight_factor (D / A)^2`` with ``D`` and ``A``
the RMS sideways displacement and the RMS sideways acceleration of the positives
(:func:`detour_weight`), time units^4: the acceleration term weighs as much as the
displacement term for a bump lasting about ``weight_factor^(1/4) sqrt(D / A)``, so it keeps
the offset smooth at the scale of the control points' spacing without widening a detour to
the demonstrations' time scale (in the tests' closed-form cases it is 11-22 % of ``J`` at
the minimum; the deformation reported is the RMSE alone).

The solver is a sequence of QPs on linearised clearances (:func:`minimal_detour`): at each
iterate the clearance of every checked point is linearised (an analytic gradient, or a
finite difference of a black-box per-sample clearance such as the Panda executor's), the QP
``min J`` subject to the linearised clearances >= margin and a trust region on the control
points is solved by SLSQP in whitened coordinates (``J = |u|^2``, so that SLSQP's first
quasi-Newton model is exact), and the step is accepted when the merit ``J + mu * (largest
violation)``, evaluated on the real clearance, falls by a tenth of what the model promised.
An infeasible linearisation (a deficit larger than the trust region) first asks a linear
program (HiGHS) for the smallest uniform relaxation that the region allows. Everything is
deterministic: the same inputs give the same answer to the last bit on one machine.

Obstacles with an analytic signed distance (:func:`circle_distance`, :func:`box_distance`,
:class:`ObstacleClearance`) give exact gradients, and each straight segment between two
samples is checked at its point nearest the obstacle (as the 2-D executor checks segments).
The distance to a box is not smooth inside it (the nearest face switches across its
diagonals) nor on its edges and corners; the gradient there is the nearest face's normal (a
valid subgradient), the trust region and the merit test take the steps across the switches,
and at the solution the points sit a margin outside the box, where its distance is
continuously differentiable (the grown box has rounded edges). Inside a box the nearest face
can be the wrong way out: a plan that crosses the box from one side to the other would have
its deep samples pushed back to either side, and the path would jump over the box between
two samples. The samples inside leave by :func:`box_escape_faces` instead (the face the plan
dips in by, or, for a crossing, the cheapest face of the other axes).

The answer is a local minimiser in the homotopy class the linearisation at ``p0`` points to
(the side of the obstacle the plan already leans to); it is not checked against the other
side.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import cholesky, solve_triangular
from scipy.optimize import linprog, minimize

__all__ = ["DETOUR", "DetourResult", "ObstacleClearance", "bspline_basis", "box_distance",
           "box_escape_faces", "case_detour", "circle_distance", "clamped_knots", "deformation",
           "detour_method", "detour_weight", "lambda0_plan", "minimal_detour", "sideways"]

WEIGHT_FACTOR = 1e-3
"""``w = WEIGHT_FACTOR * (RMS sideways displacement / RMS sideways acceleration)^2``."""

N_CONTROL = 32
"""Control points per dimension of the offset (the first and last two fixed at 0)."""


# --------------------------------------------------------------------------- B-spline basis

def clamped_knots(n_control, degree=3):
    """Knot vector (n_control + degree + 1,) of a clamped uniform B-spline on [0, 1]."""
    if n_control < degree + 1:
        raise ValueError(f"n_control must be at least degree + 1 = {degree + 1}, got "
                         f"{n_control}.")
    inner = np.linspace(0.0, 1.0, n_control - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def bspline_basis(s, n_control, degree=3, derivative=0):
    """Basis matrix of a clamped uniform B-spline.

    Parameters
    ----------
    s : array-like of shape (n,)
        Normalised times in [0, 1].
    n_control : int
        Control points K (>= degree + 1).
    degree : int, default=3
    derivative : int, default=0
        Derivative order with respect to ``s``.

    Returns
    -------
    ndarray of shape (n, n_control)
        ``B[i, k]``: the k-th basis function (or its derivative) at ``s[i]``; the spline of
        control points ``c`` (K, D) is ``B @ c`` (n, D). The rows of the value basis sum to 1,
        ``B[0] = e_0`` and ``B[-1] = e_{K-1}``.
    """
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    spline = BSpline(clamped_knots(n_control, degree), np.eye(n_control), degree,
                     extrapolate=False)
    if derivative:
        spline = spline.derivative(derivative)
    out = spline(s)
    return np.nan_to_num(out, nan=0.0)


# --------------------------------------------------------------------------- signed distances

def circle_distance(points, center, radius):
    """Signed distance to a circle (2-D) or sphere, and its gradient.

    Parameters
    ----------
    points : array-like of shape (m, D)
    center : array-like of shape (D,)
    radius : float
        Position units (> 0).

    Returns
    -------
    distance : ndarray of shape (m,)
        ``|p - center| - radius`` (negative inside), position units.
    gradient : ndarray of shape (m, D)
        ``(p - center) / |p - center|`` (unit vectors; at the centre itself ``e_0``).
    """
    p = np.atleast_2d(np.asarray(points, float))
    rel = p - np.asarray(center, float)
    norm = np.linalg.norm(rel, axis=1)
    grad = np.zeros_like(rel)
    ok = norm > 0
    grad[ok] = rel[ok] / norm[ok, None]
    grad[~ok, 0] = 1.0
    return norm - float(radius), grad


def box_distance(points, lo, hi, faces=None):
    """Signed distance to an axis-aligned box, and its gradient.

    Parameters
    ----------
    points : array-like of shape (m, D)
    lo, hi : array-like of shape (D,)
        The box's corners (``lo < hi``), position units.
    faces : sequence of (axis, sign), optional
        The faces a point inside may leave by (``sign`` -1: the ``lo`` face of ``axis``, +1:
        the ``hi`` face); default all. See :func:`box_escape_faces`.

    Returns
    -------
    distance : ndarray of shape (m,)
        Outside: the Euclidean distance to the box; inside: minus the distance to the
        nearest face (of ``faces``; 0 on the surface), position units.
    gradient : ndarray of shape (m, D)
        Unit vectors. Outside: from the box's nearest point to ``p`` (continuous there);
        inside and on the surface: the outward normal of the nearest face, the first of
        ``faces`` (default: the lowest axis, ``-`` before ``+``) on a tie: the diagonals
        inside, the edges and corners.
    """
    p = np.atleast_2d(np.asarray(points, float))
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    if np.any(hi <= lo):
        raise ValueError(f"box hi must exceed lo on every axis, got lo {lo}, hi {hi}.")
    dim = p.shape[1]
    if faces is None:
        faces = [(k, sg) for k in range(dim) for sg in (-1, 1)]
    faces = [(int(k), 1 if sg > 0 else -1) for k, sg in faces]
    if not faces:
        raise ValueError("faces must name at least one face.")
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    rel = p - mid
    q = np.abs(rel) - half                    # per axis: > 0 beyond that pair of faces
    out = np.maximum(q, 0.0)
    out_norm = np.linalg.norm(out, axis=1)
    outside = out_norm > 0
    sign = np.where(rel >= 0, 1.0, -1.0)
    grad = np.zeros_like(p)
    grad[outside] = sign[outside] * out[outside] / out_norm[outside, None]
    # inside: the signed distance to each allowed face's plane (<= 0), the largest wins
    axes = np.array([k for k, _ in faces])
    signs = np.array([sg for _, sg in faces], float)
    to_face = signs * rel[:, axes] - half[axes]                # (m, n_faces)
    best = np.argmax(to_face, axis=1)
    distance = np.where(outside, out_norm, to_face[np.arange(len(p)), best])
    rows = np.flatnonzero(~outside)
    grad[rows, axes[best[rows]]] = signs[best[rows]]
    return distance, grad


def _crossed_face(a, b, lo, hi):
    """The face (axis, sign) by which the segment from ``a`` (outside) enters the box at b."""
    best, face = -np.inf, None
    for k in range(len(a)):
        if a[k] < lo[k] or a[k] > hi[k]:
            plane = lo[k] if a[k] < lo[k] else hi[k]
            t = (plane - a[k]) / (b[k] - a[k])
            if t > best:
                best, face = t, (k, -1 if a[k] < lo[k] else 1)
    return face


def box_escape_faces(lo, hi, plan):
    """The faces by which a plan's samples inside a box should leave it.

    A plan that dips into the box and out by the same face, or by two adjacent ones (a
    corner), leaves by those. A plan that crosses it, in by one face and out by the opposite,
    must go round, and the samples inside must not be pushed back to either end (the nearest
    face of a deep sample near a side would do it, and the path would then jump across the
    box between two samples): they leave by the one face of the other axes that needs the
    smallest move of the deepest sample (a tie: the lowest axis, ``-`` first).

    Parameters
    ----------
    lo, hi : array-like of shape (D,)
    plan : array-like of shape (n, D)

    Returns
    -------
    list of (axis, sign) or None
        None (every face) when no sample is inside, or the plan starts or ends inside.
    """
    plan = np.asarray(plan, float)
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    inside = np.flatnonzero(np.all((plan >= lo) & (plan <= hi), axis=1))
    if inside.size == 0 or inside[0] == 0 or inside[-1] == len(plan) - 1:
        return None
    first, last = inside[0], inside[-1]
    entry = _crossed_face(plan[first - 1], plan[first], lo, hi)
    leave = _crossed_face(plan[last + 1], plan[last], lo, hi)
    if entry[0] != leave[0] or entry[1] == leave[1]:
        return sorted({entry, leave})
    pts = plan[inside]
    costs = [(float(np.max(hi[k] - pts[:, k])) if sg > 0 else float(np.max(pts[:, k] - lo[k])),
              k, sg) for k in range(plan.shape[1]) if k != entry[0] for sg in (-1, 1)]
    _, k, sg = min(costs)
    return [(k, sg)]


class ObstacleClearance:
    """Signed distance of points to each of several circles/spheres and axis-aligned boxes.

    Parameters
    ----------
    obstacles : sequence of dict
        ``{"kind": "circle", "center": (D,), "radius": r}`` or ``{"kind": "box", "lo": (D,),
        "hi": (D,)}`` (the benchmark's ``ObstacleCase.shape``; extra keys ignored).
    plan : array-like of shape (n, D), optional
        The plan to deform: each box's samples inside leave by :func:`box_escape_faces` of
        it (default: every face).

    Calling it on ``points`` (m, D) returns ``(distance (m, n_obstacles), gradient (m,
    n_obstacles, D))``: the analytic clearance of :func:`minimal_detour`.
    """

    def __init__(self, obstacles, plan=None):
        if isinstance(obstacles, dict):
            obstacles = [obstacles]
        self.obstacles = []
        for ob in obstacles:
            kind = ob.get("kind")
            if kind == "circle":
                self.obstacles.append(("circle", np.asarray(ob["center"], float),
                                       float(ob["radius"])))
            elif kind == "box":
                lo, hi = np.asarray(ob["lo"], float), np.asarray(ob["hi"], float)
                faces = None if plan is None else box_escape_faces(lo, hi, plan)
                self.obstacles.append(("box", lo, hi, faces))
            else:
                raise ValueError(f"obstacle kind must be 'circle' or 'box', got {kind!r}.")
        if not self.obstacles:
            raise ValueError("obstacles must hold at least one obstacle.")

    def __call__(self, points):
        points = np.atleast_2d(np.asarray(points, float))
        dist = np.empty((points.shape[0], len(self.obstacles)))
        grad = np.empty((points.shape[0], len(self.obstacles), points.shape[1]))
        for j, (kind, *geometry) in enumerate(self.obstacles):
            f = circle_distance if kind == "circle" else box_distance
            dist[:, j], grad[:, j] = f(points, *geometry)
        return dist, grad


# --------------------------------------------------------------------------- the weight

def sideways(path):
    """Components (n, D) of ``path - path[0]`` perpendicular to its first -> last chord."""
    path = np.asarray(path, float)
    rel = path - path[0]
    chord = path[-1] - path[0]
    norm = np.linalg.norm(chord)
    if norm == 0:
        return rel
    axis = chord / norm
    return rel - np.outer(rel @ axis, axis)


def detour_weight(positives, factor=WEIGHT_FACTOR):
    """``w = factor (D / A)^2``: D, A the positives' RMS sideways displacement, acceleration.

    Parameters
    ----------
    positives : list of (times (M,), positions (M, D))
        Each positive's sideways part is taken against its own first -> last chord; its
        acceleration by two ``np.gradient`` passes over its own times.
    factor : float, default=1e-3

    Returns
    -------
    float
        ``w``, time units^4 (s^4), so that ``w |d''|^2`` has the units of ``|d|^2``.
    """
    disp, acc = [], []
    for t, p in positives:
        side = sideways(p)
        a = np.gradient(np.gradient(side, t, axis=0), t, axis=0)
        disp.append(np.sum(side ** 2, axis=1))
        acc.append(np.sum(a ** 2, axis=1))
    d_rms = np.sqrt(np.mean(np.concatenate(disp)))
    a_rms = np.sqrt(np.mean(np.concatenate(acc)))
    if not (np.isfinite(a_rms) and a_rms > 0):
        raise ValueError("positives must bend sideways (their RMS sideways acceleration is 0).")
    return float(factor * (d_rms / a_rms) ** 2)


# --------------------------------------------------------------------------- the solver

@dataclasses.dataclass
class DetourResult:
    """What :func:`minimal_detour` found.

    Attributes
    ----------
    path : ndarray of shape (n, D)
        ``p0 + offset`` at the plan's times.
    offset : ndarray of shape (n, D)
        ``d(t_i)``.
    control_points : ndarray of shape (K, D)
        Of the offset's B-spline (rows 0, 1, K-2, K-1 are 0).
    deformation : float
        ``sqrt(mean_i |d(t_i)|^2)``: RMSE of ``path`` to ``p0``, position units.
    objective : float
        ``mean |d|^2 + w mean |d''|^2`` (position units^2).
    clearance : float
        Smallest clearance of the checked points minus the margin (>= 0: clear as the solver
        sees it), position units.
    confirmed_clearance : float or None
        ``confirm(path)`` minus the margin (the executor's verdict), None without ``confirm``.
    cleared : bool
        ``confirmed_clearance >= 0`` (``clearance >= 0`` without ``confirm``).
    status : str
        ``"already_clear"``, ``"converged"``, ``"max_iter"``, ``"stalled"`` (the trust region
        shrank below ``xtol`` first) or ``"infeasible"`` (still a deficit at the end).
    n_iter : int
        QPs solved (all confirmation rounds).
    n_evaluations : int
        Calls of the clearance function (the 3-D executor's rollouts, finite differences
        included), plus those of ``confirm``.
    n_confirm : int
        Confirmation rounds (the target raised by the executor's deficit after each failure).
    solve_time : float
        Wall time, s.
    weight : float
        ``w``, time units^4.
    n_control : int
    """

    path: np.ndarray
    offset: np.ndarray
    control_points: np.ndarray
    deformation: float
    objective: float
    clearance: float
    confirmed_clearance: float | None
    cleared: bool
    status: str
    n_iter: int
    n_evaluations: int
    n_confirm: int
    solve_time: float
    weight: float
    n_control: int


_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


class _Problem:
    """The fixed parts: basis, whitening, the rows checked and the clearance call."""

    def __init__(self, p0, times, clearance, gradient, n_control, weight, segments,
                 fd_step):
        self.p0 = p0
        n, self.dim = p0.shape
        t = times - times[0]
        span = t[-1]
        s = t / span
        basis = bspline_basis(s, n_control)
        accel = bspline_basis(s, n_control, derivative=2) / span ** 2
        self.free = np.arange(2, n_control - 2)
        self.B = basis[:, self.free]                       # (n, nf)
        self.A = accel[:, self.free]
        self.H = (self.B.T @ self.B + weight * (self.A.T @ self.A)) / n
        L = cholesky(self.H, lower=True)                   # H = L L^T
        self.M = solve_triangular(L.T, np.eye(len(self.free)), lower=False)   # c = M z
        self.BM = self.B @ self.M                          # (n, nf)
        self.gradient = gradient
        self.segments = bool(segments) and gradient == "analytic"
        self.clearance = clearance
        self.fd_step = fd_step
        self.n_evaluations = 0

    def path(self, c):
        """Path (n, D) for free control points ``c`` (nf, D)."""
        return self.p0 + self.B @ c

    def values(self, c, with_gradient, base=None):
        """The clearance rows at ``c``: ``(values (r,), gradients (r, D) or None, W (r, nf))``.

        A row's point is ``W M^-1 c`` plus the same weights of ``p0``: a sample's (a row of
        ``B``), or, with ``segments``, the point of a segment nearest the obstacle (its own
        weights of the two samples, the envelope theorem giving the gradient). ``base``: the
        black box's values at ``c``, already known (only the differences run).
        """
        path = self.path(c)
        if self.gradient == "analytic":
            if self.segments:
                return self._segment_rows(path)
            self.n_evaluations += 1
            dist, grad = self._points(path)
            k = dist.shape[1]
            return dist.ravel(), grad.reshape(-1, self.dim), np.repeat(self.BM, k, axis=0)
        v = self._black_box(path) if base is None else base
        if not with_gradient:
            return v, None, self.BM
        g = np.empty((len(v), self.dim))
        h = self.fd_step
        for d in range(self.dim):
            e = np.zeros(self.dim)
            e[d] = h
            g[:, d] = (self._black_box(path + e) - self._black_box(path - e)) / (2 * h)
        return v, g, self.BM

    def _points(self, q):
        dist, grad = self.clearance(q)
        dist = np.asarray(dist, float).reshape(q.shape[0], -1)
        grad = np.asarray(grad, float).reshape(q.shape[0], dist.shape[1], self.dim)
        return dist, grad

    def _segment_rows(self, path, n_golden=48):
        """Each segment's point nearest each obstacle (a golden-section search in u)."""
        self.n_evaluations += 1
        a, b = path[:-1], path[1:]
        m = a.shape[0]
        k = self._points(path[:1])[0].shape[1]
        pick = np.arange(m * k), np.tile(np.arange(k), m)

        def at(u):                                          # u (m, k) -> distance (m, k)
            q = a[:, None, :] + u[..., None] * (b - a)[:, None, :]
            return self._points(q.reshape(-1, self.dim))[0][pick].reshape(m, k)

        lo, hi = np.zeros((m, k)), np.ones((m, k))
        x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
        f1, f2 = at(x1), at(x2)
        for _ in range(n_golden):
            left = f1 <= f2                                 # the minimum lies in [lo, x2]
            hi = np.where(left, x2, hi)
            lo = np.where(left, lo, x1)
            x1n = np.where(left, hi - _GOLDEN * (hi - lo), x2)
            x2n = np.where(left, x1, lo + _GOLDEN * (hi - lo))
            x1, x2 = x1n, x2n
            fn = at(np.where(left, x1, x2))
            f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
        # the ends too (a convex distance may be smallest there)
        cand = np.stack([np.zeros((m, k)), np.ones((m, k)), 0.5 * (lo + hi)])
        vals = np.stack([at(u) for u in cand])
        u = np.take_along_axis(cand, np.argmin(vals, axis=0)[None], axis=0)[0]
        q = a[:, None, :] + u[..., None] * (b - a)[:, None, :]
        dist, grad = self._points(q.reshape(-1, self.dim))
        v = dist[pick]
        g = grad[pick]
        uu = u.reshape(-1)
        seg = np.repeat(np.arange(m), k)
        W = (1.0 - uu)[:, None] * self.BM[seg] + uu[:, None] * self.BM[seg + 1]
        return v, g, W

    def _black_box(self, path):
        self.n_evaluations += 1
        v = np.asarray(self.clearance(path), float).ravel()
        if v.shape != (path.shape[0],):
            raise ValueError(f"clearance must return one value per sample ({path.shape[0]}),"
                             f" got shape {v.shape}.")
        return v

    def objective(self, c):
        return float(np.sum(c * (self.H @ c)))


def _relaxation(J, rhs, trust, M):
    """Smallest ``t >= 0`` with ``J x + t >= rhs`` and ``|M x|_inf <= trust`` per dimension.

    ``J`` (r, nf D) in whitened, scaled coordinates; an LP (HiGHS, deterministic). Returns
    ``(t, x)``: ``x`` a point that achieves it (the QP's feasible start), None on failure.
    """
    nvar = J.shape[1]
    nf = M.shape[0]
    dim = nvar // nf
    Mb = np.kron(np.eye(dim), M)
    A = np.vstack([np.hstack([-J, -np.ones((J.shape[0], 1))]),
                   np.hstack([Mb, np.zeros((nvar, 1))]),
                   np.hstack([-Mb, np.zeros((nvar, 1))])])
    b = np.concatenate([-rhs, np.full(2 * nvar, trust)])
    cost = np.zeros(nvar + 1)
    cost[-1] = 1.0
    bounds = [(None, None)] * nvar + [(0.0, None)]
    res = linprog(cost, A_ub=A, b_ub=b, bounds=bounds, method="highs")
    if res.status != 0:
        return (float(np.max(rhs)) if rhs.size else 0.0), None
    return float(res.x[-1]), res.x[:-1]


def _qp_step(u, J, rhs, trust, M, x0=None):
    """Whitened QP: ``min 0.5 |u + x|^2`` s.t. ``J x >= rhs``, ``|M x|_inf <= trust``.

    From a feasible ``x0`` (default 0) SLSQP's first quasi-Newton model is the QP itself (the
    Hessian is the identity) and it stops after two iterations.
    """
    nf = M.shape[0]
    dim = u.size // nf
    Mb = np.kron(np.eye(dim), M)

    def cons(x):
        return np.concatenate([J @ x - rhs, trust - Mb @ x, trust + Mb @ x])

    G = np.vstack([J, -Mb, Mb])
    res = minimize(lambda x: 0.5 * float(np.sum((u + x) ** 2)),
                   np.zeros_like(u) if x0 is None else x0,
                   jac=lambda x: u + x, method="SLSQP",
                   constraints=[dict(type="ineq", fun=cons, jac=lambda x: G)],
                   options=dict(maxiter=200, ftol=1e-15))
    return res.x


def minimal_detour(p0, times, clearance, margin, positives=None, *, n_control=N_CONTROL,
                   weight=None, weight_factor=WEIGHT_FACTOR, gradient="analytic",
                   trust_region=None, fd_step=None, clearance_tol=None, xtol=None,
                   max_iter=200, segments=True, initial=None, confirm=None, max_confirm=3):
    """The smallest smooth offset of ``p0`` that clears the obstacle by ``margin``.

    Parameters
    ----------
    p0 : array-like of shape (n, D)
        The plan (the lambda = 0 plan of a case), position units.
    times : array-like of shape (n,)
        Its sample times (strictly increasing), time units (s); kept.
    clearance : callable
        ``gradient="analytic"``: ``clearance(points (m, D)) -> (distance (m,) or (m, k),
        gradient (m, D) or (m, k, D))``, each value the signed distance of one point to one
        obstacle (e.g. :class:`ObstacleClearance`). ``gradient="fd"``: a black box
        ``clearance(path (n, D)) -> (n,)``, the clearance at each sample of a whole path (e.g.
        a simulator's rollout); its gradient is a central difference that shifts the whole
        path by ``fd_step`` along each axis (a sample's clearance taken to depend on its own
        position).
    margin : float
        Required clearance, position units: the path is clear where every value >= margin.
    positives : list of (times (M,), positions (M, D)), optional
        For the weight (:func:`detour_weight`); needed unless ``weight`` is given.
    n_control : int, default=32
        Control points K per dimension (>= 5; the first and last two are 0).
    weight : float, optional
        ``w`` (time units^4); default ``detour_weight(positives, weight_factor)``.
    weight_factor : float, default=1e-3
    gradient : {"analytic", "fd"}, default="analytic"
    trust_region : float, optional
        Largest move of a control point in one step (position units; the path moves no more:
        the basis is non-negative and sums to 1). Default: unbounded (the region starts at
        twice the deficit and grows or shrinks with the steps).
    fd_step : float, optional
        ``gradient="fd"``: default ``1e-3`` of ``p0``'s extent (its bounding box diagonal).
    clearance_tol : float, optional
        The solver asks for ``margin + clearance_tol``; default ``1e-5`` of the extent.
    xtol : float, optional
        Converged when an accepted step moves no control point more than this (with the
        path clear); default ``1e-7`` of the extent.
    max_iter : int, default=200
        QPs per confirmation round.
    segments : bool, default=True
        ``gradient="analytic"``: check every straight segment between two samples at its
        point nearest each obstacle (as an executor that checks segments does), not only the
        samples.
    initial : array-like of shape (n_control, D), optional
        Control points to start from (a previous answer's ``control_points``; its rows 0, 1,
        K-2 and K-1 are ignored); default 0, the plan itself.
    confirm : callable, optional
        ``confirm(path (n, D)) -> float``: the smallest clearance a trusted checker (the case's
        executor) sees, comparable to ``clearance``'s values; when it is below ``margin`` the
        solver asks for that much more clearance and goes on, at most ``max_confirm`` times.
    max_confirm : int, default=3

    Returns
    -------
    DetourResult
    """
    t0 = time.perf_counter()
    p0 = np.asarray(p0, float)
    times = np.asarray(times, float)
    if p0.ndim != 2 or times.shape != (p0.shape[0],):
        raise ValueError(f"p0 must be (n, D) and times (n,), got {p0.shape} and {times.shape}.")
    if p0.shape[0] < 4 or np.any(np.diff(times) <= 0):
        raise ValueError("times must increase strictly over at least 4 samples.")
    if n_control < 5:
        raise ValueError(f"n_control must be >= 5 (4 fixed control points), got {n_control}.")
    if gradient not in ("analytic", "fd"):
        raise ValueError(f"gradient must be 'analytic' or 'fd', got {gradient!r}.")
    if weight is None:
        if positives is None:
            raise ValueError("positives (or weight) are needed for the weight w.")
        weight = detour_weight(positives, weight_factor)
    extent = float(np.linalg.norm(p0.max(axis=0) - p0.min(axis=0))) or 1.0
    fd_step = 1e-3 * extent if fd_step is None else float(fd_step)
    clearance_tol = 1e-5 * extent if clearance_tol is None else float(clearance_tol)
    xtol = 1e-7 * extent if xtol is None else float(xtol)
    tr_max = np.inf if trust_region is None else float(trust_region)

    prob = _Problem(p0, times, clearance, gradient, n_control, float(weight),
                    segments, fd_step)
    c = np.zeros((len(prob.free), p0.shape[1]))
    if initial is not None:
        initial = np.asarray(initial, float)
        if initial.shape != (n_control, p0.shape[1]):
            raise ValueError(f"initial must have shape {(n_control, p0.shape[1])}, got "
                             f"{initial.shape}.")
        c = initial[prob.free].copy()
    target = float(margin) + clearance_tol
    n_iter, n_confirm, status = 0, 0, "already_clear"
    v, _, _ = prob.values(c, with_gradient=False)
    confirmed = None
    while True:
        if np.min(v) < target or status != "already_clear" or initial is not None:
            c, v, n_it, status = _sqp(prob, c, v, target, tr_max, xtol, clearance_tol,
                                      max_iter)
            n_iter += n_it
        path = prob.path(c)
        if confirm is None:
            break
        confirmed = float(confirm(path))
        prob.n_evaluations += 1
        if confirmed >= margin or n_confirm >= max_confirm \
                or status not in ("converged", "already_clear", "stalled"):
            break
        n_confirm += 1                 # the checker sees a deficit: ask for that much more
        target += (margin - confirmed) + clearance_tol
        status = "converged"
    clear_seen = float(np.min(v)) - float(margin)
    if clear_seen < 0 and status in ("converged", "stalled"):
        status = "infeasible"
    c_full = np.zeros((n_control, p0.shape[1]))
    c_full[prob.free] = c
    offset = path - p0
    cleared = confirmed >= margin if confirmed is not None else clear_seen >= 0
    return DetourResult(
        path=path, offset=offset, control_points=c_full,
        deformation=float(np.sqrt(np.mean(np.sum(offset ** 2, axis=1)))),
        objective=prob.objective(c), clearance=clear_seen,
        confirmed_clearance=None if confirmed is None else confirmed - float(margin),
        cleared=bool(cleared), status=status, n_iter=n_iter,
        n_evaluations=prob.n_evaluations, n_confirm=n_confirm,
        solve_time=time.perf_counter() - t0, weight=float(weight), n_control=int(n_control))


def _sqp(prob, c, v, target, tr_max, xtol, clearance_tol, max_iter):
    """Trust-region SQP from ``c`` (nf, D), ``v`` its clearance values.

    Returns ``(c, values at c, n_iter, status)``.

    A step is accepted when the merit ``J + mu * (largest violation of target)`` falls by at
    least a tenth of what the QP's model promised (``mu`` grows, never shrinks, to at least
    twice the objective's predicted rise per unit of predicted violation removed, so that
    the model always promises a fall); the trust region doubles after a full accepted step
    and halves (to half the step) after a rejected one. Converged: every value within
    ``clearance_tol / 2`` of the target and the QP's step no longer than ``xtol``.
    """
    dim = c.shape[1]
    feas_tol = 0.5 * clearance_tol
    v, g, W = prob.values(c, with_gradient=True, base=v)
    # variables c = scale * M u, u of order 1: the deficit, or the offset's size (warm start)
    scale = max(target - float(np.min(v)), np.sqrt(prob.objective(c)), clearance_tol)
    trust = min(tr_max, 2.0 * scale)
    u = (solve_triangular(prob.M, c, lower=False) / scale).T.ravel()     # (D nf,) dim-major
    f = prob.objective(c)
    viol = max(0.0, target - float(np.min(v)))
    analytic = prob.gradient == "analytic"
    mu = 0.0
    n_it, status = 0, "max_iter"
    while n_it < max_iter:
        n_it += 1
        keep = v - trust * np.sum(np.abs(g), axis=1) < target + feas_tol   # reachable rows
        J = np.hstack([g[keep, d:d + 1] * W[keep] for d in range(dim)])
        rhs = (target - v[keep]) / scale
        tr = trust / scale
        relax, x0 = 0.0, None
        if rhs.size and np.max(rhs) > 0:
            relax, x0 = _relaxation(J, rhs, tr, prob.M)
            relax = relax * (1 + 1e-6) + 1e-12 if relax > 1e-12 else 0.0
        x = _qp_step(u, J, rhs - relax, tr, prob.M, x0) if rhs.size else -u * min(
            1.0, tr / max(float(np.max(np.abs(prob.M @ u.reshape(dim, -1).T))), 1e-300))
        u_new = u + x
        c_new = scale * (prob.M @ u_new.reshape(dim, -1).T)
        step = float(np.max(np.abs(c_new - c)))
        f_pred = scale ** 2 * float(np.sum(u_new ** 2))
        if viol <= feas_tol and step <= xtol:
            status = "converged"
            break
        drop_viol = max(viol - relax * scale, 0.0)         # predicted
        drop_f = f - f_pred
        if drop_viol > 0:
            mu = max(mu, 2.0 * max(-drop_f, 0.0) / drop_viol)
        promised = drop_f + mu * drop_viol
        v_new, g_new, W_new = prob.values(c_new, with_gradient=analytic)
        f_new = prob.objective(c_new)
        viol_new = max(0.0, target - float(np.min(v_new)))
        achieved = (f - f_new) + mu * (viol - viol_new)
        accept = promised > 0 and achieved >= 0.1 * promised
        if accept:
            c, u, f, viol, v = c_new, u_new, f_new, viol_new, v_new
            if analytic:
                g, W = g_new, W_new
            else:
                v, g, W = prob.values(c, with_gradient=True, base=v_new)
            if step >= 0.9 * trust:
                trust = min(tr_max, 2.0 * trust)
        else:
            trust = 0.5 * min(trust, step)
            if trust < xtol:
                status = "stalled"
                break
    return c, v, n_it, status


# --------------------------------------------------------------------------- the benchmark

DETOUR = "minimal detour (knows the obstacle)"
"""Its method name in ``pndmp experiment obstacles``."""

DETOUR_3D = dict(trust_region=0.01, fd_step=5e-4, xtol=1e-5, max_iter=40)
"""Solver settings of the 3-D cases (m): the executor's per-sample clearance, a central
difference of 0.5 mm, a 10 mm trust region, converged at steps below 0.01 mm."""

DETOUR_2D = dict(segments=True)
"""Solver settings of the 2-D cases: the analytic distance of each segment's nearest point
(then, for a box, of the waypoints: :func:`case_detour`)."""


class _Plan:
    """A trajectory-like object (``t``, ``position``) for an executor."""

    def __init__(self, t, position):
        self.t = np.asarray(t, float)
        self.position = np.asarray(position, float)


def lambda0_plan(case):
    """``(times (n,), p0 (n, D))``: the case's lambda = 0 plan, up to x = 1.

    The plan its obstacle was placed against (``case.make_model(0.0)``); what every method's
    deformation is measured from.
    """
    from ._common import shape_of

    traj = case.make_model(0.0).generate(case.start, case.goal)
    p0 = np.array(shape_of(traj), float)
    return np.array(traj.t[:p0.shape[0]], float), p0


def deformation(path, p0):
    """RMSE of ``path`` to ``p0`` over the motion (``path`` resampled to ``len(p0)``)."""
    from ._common import resample

    path = resample(np.asarray(path, float), len(p0))
    return float(np.sqrt(np.mean(np.sum((path - np.asarray(p0, float)) ** 2, axis=1))))


def _executor_obstacles(executor, shape):
    """The 2-D obstacles as the executor holds them (circles' ``centers``/``radii``, boxes'
    ``lows``/``highs``), else the case's drawing ``shape``."""
    if hasattr(executor, "centers") and hasattr(executor, "radii"):
        return [dict(kind="circle", center=c, radius=float(r))
                for c, r in zip(np.asarray(executor.centers), np.asarray(executor.radii))]
    if hasattr(executor, "lows") and hasattr(executor, "highs"):
        return [dict(kind="box", lo=lo, hi=hi)
                for lo, hi in zip(np.asarray(executor.lows), np.asarray(executor.highs))]
    return [shape]


def case_detour(case, times=None, p0=None, **solver):
    """:func:`minimal_detour` of an ``ObstacleCase``, confirmed by the case's executor.

    2-D (``case.unit != "m"``): the analytic distance to the executor's circles or boxes
    (those left by :func:`box_escape_faces`) and its margin, with
    :data:`DETOUR_2D`: every segment checked at its point nearest the obstacle. A box's
    executor checks the waypoints only (``BoxObstacleExecutor``), so there the answer is then
    refined with the waypoints' constraints alone, from the segments' answer (the samples'
    problem started from zero ends in worse local minima on deep boxes; the refinement can
    only lower ``J``). 3-D: the executor's per-sample clearance (``info["clearance"]`` of its
    rollout), the margin its required clearance, with :data:`DETOUR_3D`. In both,
    ``confirm`` is the executor's own verdict on the deformed plan (its ``min_clearance``, as
    the benchmark reads it: clear when >= the required clearance).
    """
    if p0 is None:
        times, p0 = lambda0_plan(case)
    executor = case.make_executor()
    n = p0.shape[0]
    required = float(case.required_clearance)
    if case.unit == "m":
        margin = required

        def clearance(path):
            out = executor.execute(_Plan(times, path))
            return np.asarray(out.info["clearance"], float)[:n]

        def confirm(path):
            return float(executor.execute(_Plan(times, path)).min_clearance)

        kwargs = dict(DETOUR_3D, gradient="fd")
        kwargs.update(solver)
        return minimal_detour(p0, times, clearance, margin, case.positives, confirm=confirm,
                              **kwargs)
    margin = float(getattr(executor, "margin", case.meta.get("margin", 0.0)))
    obstacles = _executor_obstacles(executor, case.shape)
    clearance = ObstacleClearance(obstacles, plan=p0)

    def confirm(path):
        out = executor.execute(_Plan(times, path))
        return float(out.min_clearance) - required + margin

    kwargs = dict(DETOUR_2D, gradient="analytic")
    kwargs.update(solver)
    res = minimal_detour(p0, times, clearance, margin, case.positives, confirm=confirm,
                         **kwargs)
    if any(ob["kind"] == "box" for ob in obstacles) and res.cleared and res.deformation > 0 \
            and "segments" not in solver:
        kwargs["segments"] = False
        fine = minimal_detour(p0, times, clearance, margin, case.positives, confirm=confirm,
                              initial=res.control_points, **kwargs)
        if fine.cleared and fine.objective <= res.objective:
            fine.n_iter += res.n_iter
            fine.n_evaluations += res.n_evaluations
            fine.solve_time += res.solve_time
            return fine
        res.n_iter += fine.n_iter
        res.n_evaluations += fine.n_evaluations
        res.solve_time += fine.solve_time
    return res


def detour_method(case, *, max_iter, report, name=DETOUR):
    """The minimal detour as a method of the obstacles benchmark (one confirmed plan).

    ``max_iter`` is ignored (it is no rollout loop): ``n_iter`` is 1, the plan the executor
    confirms; the solver's QPs, rollouts and time are in ``sqp_iterations``,
    ``n_evaluations`` and ``solve_time_s`` (also ``wall_time_per_iteration_s``).
    """
    del max_iter
    scale = 1e3 if case.unit == "m" else 1.0
    res = case_detour(case)
    report(f"[obstacles] {case.scenario} {case.name} | {name} | {res.status}: "
           f"{'clear' if res.cleared else 'collision'}, clearance "
           f"{scale * res.confirmed_clearance:.4g}, deformation {scale * res.deformation:.4g},"
           f" {res.n_iter} QPs, {res.n_evaluations} evaluations, {res.solve_time:.2f} s")
    final = float(res.confirmed_clearance)
    return dict(cleared=bool(res.cleared), status="success" if res.cleared else res.status,
                solver_status=res.status, n_iter=1, final_clearance=final, path=res.path,
                wall_time_per_iteration_s=res.solve_time, solve_time_s=res.solve_time,
                sqp_iterations=res.n_iter, n_evaluations=res.n_evaluations,
                n_confirm=res.n_confirm, objective=res.objective, weight=res.weight,
                n_control=res.n_control, max_move_from_first_plan=0.0,
                iterations=[dict(iteration=1, success=bool(res.cleared), min_clearance=final,
                                 wall_time_s=res.solve_time)])
