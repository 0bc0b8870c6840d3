"""Reproducible negative demonstrations: a positive with a smooth local deformation.

The paper's negatives for the letters are failed writings, which are not published. They are
generated here, reproducibly from a seed, as *a positive demonstration with one segment pushed
sideways*: a failed writing that keeps the letter's start, end and timing but bulges where the
writer slipped.

Generator (:func:`deform_segment`), for a demo y(x) in normalised time x = t / T in [0, 1]:

    y~(x) = y(x) + A * b((x - c) / (w / 2)) * n,     b(u) = (1 + cos(pi u)) / 2 for |u| < 1,

with b the raised-cosine bump (C1, zero outside the segment [c - w/2, c + w/2]), A the
amplitude in position units and n a fixed unit direction: by default the left normal of the
segment's mean direction of motion (bump-weighted mean velocity, 2-D), times a sign.

:func:`make_letter_negatives` draws, from ``random_state``, for each negative: the source
positive (uniform over the demos), the segment centre c ~ U(0.25, 0.75) and the side
(+1 or -1 with equal odds); the width ``w`` (default 0.25, i.e. 50 of 200 samples) and the
amplitude ``A = amplitude * size`` (default 0.15 of the letter's size, the largest extent of
the positives' bounding box) are fixed. The start and goal are never moved (c +- w/2 stays in
[0.1, 0.9]).
"""
from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ..validation import check_array, check_random_state, check_scalar

__all__ = ["NegativeSpec", "deform_segment", "make_letter_negatives"]


@dataclass(frozen=True)
class NegativeSpec:
    """How one negative was made (JSON-able with ``dataclasses.asdict``).

    Attributes
    ----------
    source : int
        Index of the positive demonstration it deforms.
    center : float
        Segment centre c in normalised time.
    width : float
        Segment width w in normalised time.
    amplitude : float
        Signed amplitude (sign = side), position units.
    direction : tuple of float
        Unit direction n of the displacement (before the sign).
    """

    source: int
    center: float
    width: float
    amplitude: float
    direction: tuple


def _split(demo):
    if isinstance(demo, tuple):
        times, pos = demo
        pos = check_array(pos, "positions", ndim=2, min_rows=3)
        times = check_array(times, "times", ndim=1)
        if times.shape[0] != pos.shape[0]:
            raise ValueError(
                f"times must have shape ({pos.shape[0]},), got {times.shape}.")
        return times, pos
    pos = check_array(demo, "demo", ndim=2, min_rows=3)
    return None, pos


def _bump(x, center, width):
    u = np.clip(np.abs(x - center) / (0.5 * width), 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * u))


def _segment_normal(pos, weights):
    """Left normal of the bump-weighted mean direction of motion (2-D)."""
    vel = np.gradient(pos, axis=0)
    mean = weights @ vel
    norm = np.linalg.norm(mean)
    if norm == 0:  # a segment at rest: fall back to the chord of the whole demo
        mean = pos[-1] - pos[0]
        norm = np.linalg.norm(mean)
        if norm == 0:
            mean, norm = np.array([1.0, 0.0]), 1.0
    tangent = mean / norm
    return np.array([-tangent[1], tangent[0]])


def deform_segment(demo, center, width, amplitude, *, direction=None):
    """Deform one segment of a demonstration with a smooth sideways bump.

    Parameters
    ----------
    demo : array-like of shape (M, n_dims), or (times (M,), positions (M, n_dims))
    center : float
        Segment centre in normalised time, in [0, 1].
    width : float
        Segment width in normalised time, in (0, 2].
    amplitude : float
        Signed displacement at the centre, position units.
    direction : array-like of shape (n_dims,), optional
        Displacement direction (normalised here). Default: the left normal of the segment's
        mean direction of motion (2-D demos only).

    Returns
    -------
    deformed : same form as ``demo``
        A new array (or tuple with a copy of the times); the input is not modified.
    direction : ndarray of shape (n_dims,)
        The unit direction used.
    """
    times, pos = _split(demo)
    check_scalar(center, "center", low=0.0, high=1.0)
    check_scalar(width, "width", low=0.0, high=2.0, low_closed=False)
    check_scalar(amplitude, "amplitude")
    x = np.linspace(0.0, 1.0, pos.shape[0]) if times is None else \
        (times - times[0]) / (times[-1] - times[0])
    b = _bump(x, center, width)
    if direction is None:
        if pos.shape[1] != 2:
            raise ValueError(
                f"direction must be given for {pos.shape[1]}-D demos, got None.")
        direction = _segment_normal(pos, b / b.sum())
    else:
        direction = check_array(direction, "direction", ndim=1)
        if direction.shape != (pos.shape[1],) or np.linalg.norm(direction) == 0:
            raise ValueError(
                f"direction must be a non-zero vector of shape ({pos.shape[1]},), "
                f"got {direction.tolist()}.")
        direction = direction / np.linalg.norm(direction)
    out = pos + amplitude * b[:, None] * direction[None, :]
    if times is None:
        return out, direction
    return (times.copy(), out), direction


def make_letter_negatives(positives, n_negatives=2, *, random_state=0, amplitude=0.15,
                          width=0.25):
    """Generate negatives for a letter from its positives (see the module docstring).

    Parameters
    ----------
    positives : sequence of demos, each (M, 2) or (times, positions (M, 2))
    n_negatives : int, default=2
        Two per letter, as in the paper.
    random_state : int, Generator or None, default=0
    amplitude : float, default=0.15
        Amplitude as a fraction of the letter's size (largest bounding-box extent).
    width : float, default=0.25
        Segment width in normalised time, in (0, 0.8].

    Returns
    -------
    negatives : list of demos, in the form of ``positives``
    specs : list of NegativeSpec
    """
    positives = list(positives)
    if not positives:
        raise ValueError("positives must not be empty, got 0 demos.")
    check_scalar(n_negatives, "n_negatives", kind=numbers.Integral, low=1)
    check_scalar(amplitude, "amplitude", low=0.0, low_closed=False)
    check_scalar(width, "width", low=0.0, high=0.8, low_closed=False)
    rng = check_random_state(random_state)
    stacked = np.concatenate([_split(d)[1] for d in positives], axis=0)
    size = float(np.max(stacked.max(axis=0) - stacked.min(axis=0)))
    lo, hi = max(0.25, 0.1 + width / 2), min(0.75, 0.9 - width / 2)
    negatives, specs = [], []
    for _ in range(n_negatives):
        source = int(rng.integers(len(positives)))
        center = float(rng.uniform(lo, hi))
        sign = 1.0 if rng.random() < 0.5 else -1.0
        amp = sign * amplitude * size
        neg, direction = deform_segment(positives[source], center, width, amp)
        negatives.append(neg)
        specs.append(NegativeSpec(source=source, center=center, width=float(width),
                                  amplitude=amp, direction=tuple(float(v) for v in direction)))
    return negatives, specs
