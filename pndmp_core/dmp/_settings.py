"""DMP hyperparameters as one validated, immutable value object (docs/method.md, 1.2)."""
from __future__ import annotations

import dataclasses
import math
import numbers

from ..validation import check_option, check_scalar

__all__ = ["DMPSettings", "DIFFERENTIATORS"]

#: Names accepted by ``DMPSettings.differentiator``.
DIFFERENTIATORS = ("savgol", "gradient")


@dataclasses.dataclass(frozen=True)
class DMPSettings:
    r"""Constants of the transformation and canonical systems and of force extraction.

    The transformation system, per dimension and in normalised time :math:`x = t / T`, is

    .. math:: y'' = K (g - y) - D y' + s f(s), \qquad s = \exp(-\alpha_s x).

    Parameters
    ----------
    stiffness : float, default=100.0
        :math:`K`, in 1 / (normalised time)^2; must be > 0.
    damping : float or None, default=None
        :math:`D`, in 1 / (normalised time); ``None`` means critical damping
        :math:`2 \sqrt{K}`, resolved by :attr:`effective_damping`. The field keeps the value
        given (``None`` stays ``None``) so that ``dataclasses.replace(s, stiffness=...)`` keeps
        the damping critical.
    s_end : float, default=0.01
        Phase at the end of the movement, :math:`s(1)`; must be in (0, 1).
        :math:`\alpha_s = -\ln s_{end}` (:attr:`alpha_s`).
    amplitude_scaling : bool, default=False
        Ijspeert-style scaling: divide the force by :math:`g - y_0` per dimension at
        extraction, multiply by :math:`g_{new} - y_{0,new}` at reproduction (the caller does the
        multiplication, see :func:`pndmp_core.dmp.amplitude_factors`). Off is continuous in the
        goal but not reversible; on is reversible but jumps when :math:`g - y_0` changes sign.
    scaling_threshold : float, default=0.1
        A dimension is scaled only when :math:`|g_d - y_{0,d}|` exceeds this fraction of the
        demonstration's extent (the largest peak-to-peak range over its dimensions). Below it
        the dimension is left unscaled (factor 1): some letters start and end at almost the
        same coordinate, where the factor would blow up. Must be >= 0.
    differentiator : {"savgol", "gradient"}, default="savgol"
        How :func:`~pndmp_core.dmp.extract_forcing` estimates velocity and acceleration from
        positions when they are not supplied: ``"savgol"`` is
        ``scipy.signal.savgol_filter(..., deriv=1 and 2, mode="interp")`` on the positions;
        ``"gradient"`` is ``np.gradient`` applied twice (second-order central differences,
        first-order one-sided at the ends), as used to make the letters' ``vel``/``acc``.
    savgol_window : int, default=11
        Savitzky-Golay window length in samples (odd, >= 3). Clipped to the largest odd number
        <= the number of samples for short demonstrations.
    savgol_order : int, default=4
        Savitzky-Golay polynomial order (>= 2 because the second derivative is needed, and
        < ``savgol_window``; clipped to window - 1 together with the window). The default 11/4
        was chosen on the letters B, E, Q, T, X (50 demos, ``bench/dmp_reproduction.py`` and
        a scan of window 5-21, order 2-5): reproduction with the own forcing and the demo's
        initial velocity 0.045 % (max 0.094 %) of the extent, against 0.060 % (0.092 %) for
        ``"gradient"``, with half its noise gain on s f (1.2e4 vs 2.5e4 per unit of position
        noise); order 3 at window 11 is biased (0.30 %), window 21 too (order 4: 0.57 % from
        rest).

    Raises
    ------
    TypeError
        A field of the wrong type.
    ValueError
        A field outside its domain, e.g. ``"s_end must be in (0, 1), got 1.5."``.
    """

    stiffness: float = 100.0
    damping: float | None = None
    s_end: float = 0.01
    amplitude_scaling: bool = False
    scaling_threshold: float = 0.1
    differentiator: str = "savgol"
    savgol_window: int = 11
    savgol_order: int = 4

    def __post_init__(self):
        check_scalar(self.stiffness, "stiffness", low=0.0, low_closed=False)
        check_scalar(self.damping, "damping", low=0.0, low_closed=False, allow_none=True)
        check_scalar(self.s_end, "s_end", low=0.0, high=1.0, low_closed=False, high_closed=False)
        if not isinstance(self.amplitude_scaling, bool):
            raise TypeError(
                f"amplitude_scaling must be a bool, got {self.amplitude_scaling!r} "
                f"({type(self.amplitude_scaling).__name__})."
            )
        check_scalar(self.scaling_threshold, "scaling_threshold", low=0.0)
        check_option(self.differentiator, "differentiator", DIFFERENTIATORS)
        check_scalar(self.savgol_window, "savgol_window", kind=numbers.Integral, low=3)
        if self.savgol_window % 2 != 1:
            raise ValueError(f"savgol_window must be odd, got {self.savgol_window!r}.")
        check_scalar(self.savgol_order, "savgol_order", kind=numbers.Integral, low=2,
                     high=self.savgol_window - 1)
        # Store plain Python numbers so that to_dict() is JSON-able and equality is by value.
        for name in ("stiffness", "s_end", "scaling_threshold"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.damping is not None:
            object.__setattr__(self, "damping", float(self.damping))
        object.__setattr__(self, "savgol_window", int(self.savgol_window))
        object.__setattr__(self, "savgol_order", int(self.savgol_order))

    @property
    def effective_damping(self) -> float:
        r""":math:`D` as used: ``damping``, or :math:`2 \sqrt{K}` when it is ``None``."""
        return 2.0 * math.sqrt(self.stiffness) if self.damping is None else self.damping

    @property
    def alpha_s(self) -> float:
        r"""Canonical decay rate :math:`\alpha_s = -\ln s_{end}` (per unit normalised time)."""
        return -math.log(self.s_end)

    def to_dict(self) -> dict:
        """Plain, JSON-able dict of the fields (``damping`` stays ``None`` if it was)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d) -> "DMPSettings":
        """Inverse of :meth:`to_dict`; missing keys take their defaults, unknown keys raise.

        Raises
        ------
        ValueError
            ``d`` has keys that are not fields.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(d) - set(names))
        if unknown:
            raise ValueError(
                f"settings keys must be among {', '.join(names)}, got unknown {unknown}."
            )
        return cls(**d)
