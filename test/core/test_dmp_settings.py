"""Tests of pndmp_core.dmp._settings: DMPSettings validation and serialisation."""
import dataclasses
import json
import math
import re

import pytest

from pndmp_core.dmp import DMPSettings


def test_defaults_are_critically_damped():
    s = DMPSettings()
    assert s.stiffness == 100.0
    assert s.damping is None
    assert s.effective_damping == 2.0 * math.sqrt(100.0)
    assert s.alpha_s == pytest.approx(-math.log(0.01), rel=1e-15)


def test_replace_stiffness_keeps_critical_damping():
    s = dataclasses.replace(DMPSettings(), stiffness=400.0)
    assert s.effective_damping == 40.0


def test_explicit_damping_is_used():
    assert DMPSettings(damping=3.0).effective_damping == 3.0


def test_round_trip_through_json():
    s = DMPSettings(stiffness=50, damping=7.0, s_end=0.05, amplitude_scaling=True,
                    scaling_threshold=0.2, differentiator="gradient", savgol_window=7,
                    savgol_order=3)
    d = json.loads(json.dumps(s.to_dict()))
    assert DMPSettings.from_dict(d) == s
    assert DMPSettings.from_dict({}) == DMPSettings()


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        DMPSettings().stiffness = 1.0


@pytest.mark.parametrize("kwargs, exc, msg", [
    ({"stiffness": 0.0}, ValueError, "stiffness must be in (0, inf), got 0.0."),
    ({"stiffness": -5.0}, ValueError, "stiffness must be in (0, inf), got -5.0."),
    ({"stiffness": float("nan")}, ValueError, "stiffness must be finite, got nan."),
    ({"stiffness": "100"}, TypeError, "stiffness must be a real number, got '100' (str)."),
    ({"damping": 0.0}, ValueError, "damping must be in (0, inf), got 0.0."),
    ({"s_end": 0.0}, ValueError, "s_end must be in (0, 1), got 0.0."),
    ({"s_end": 1.0}, ValueError, "s_end must be in (0, 1), got 1.0."),
    ({"s_end": 1.5}, ValueError, "s_end must be in (0, 1), got 1.5."),
    ({"amplitude_scaling": 1}, TypeError, "amplitude_scaling must be a bool, got 1 (int)."),
    ({"scaling_threshold": -0.1}, ValueError, "scaling_threshold must be in [0, inf), got -0.1."),
    ({"differentiator": "spline"}, ValueError,
     "differentiator must be one of 'savgol', 'gradient', got 'spline'."),
    ({"savgol_window": 10}, ValueError, "savgol_window must be odd, got 10."),
    ({"savgol_window": 1}, ValueError, "savgol_window must be in [3, inf), got 1."),
    ({"savgol_window": 7.0}, TypeError, "savgol_window must be an integer, got 7.0 (float)."),
    ({"savgol_order": 1}, ValueError, "savgol_order must be in [2, 10], got 1."),
    ({"savgol_window": 5, "savgol_order": 5}, ValueError,
     "savgol_order must be in [2, 4], got 5."),
])
def test_invalid_fields_raise(kwargs, exc, msg):
    with pytest.raises(exc, match=re.escape(msg)):
        DMPSettings(**kwargs)


def test_from_dict_rejects_unknown_keys():
    msg = ("settings keys must be among stiffness, damping, s_end, amplitude_scaling, "
           "scaling_threshold, differentiator, savgol_window, savgol_order, got unknown "
           "['gain'].")
    with pytest.raises(ValueError, match=re.escape(msg)):
        DMPSettings.from_dict({"gain": 1.0})
