"""Tests of the extrapolation sweep at a tiny size."""
import numpy as np

from pndmp_experiments.extrapolation import run_extrapolation


def test_extrapolation_tiny_sweep(tmp_path, letters_folder):
    result = run_extrapolation(tmp_path, seed=0, letter="E", n_sweep=9, n_components=5,
                               max_negative_weight=1.0, plot=False)
    sweep = result["sweep"]
    assert len(sweep["negative_weight"]) == 9
    np.testing.assert_allclose(sweep["negative_weight"][-1], 1.0)
    s = result["smoothness"]
    assert len(s["lipschitz"]) == 8 and len(s["curvature_values"]) == 7
    assert s["knots"][0] == 0.0 and abs(s["knots"][-1] - 0.5) < 1e-12
    # a Lipschitz-like bound: neighbouring lambda* (step 0.125) move the letter by less than
    # half its size
    size = 20.0  # letters live in about [-10, 10]
    assert max(s["lipschitz"]) * s["step"] < 0.5 * size
    assert all(np.isfinite(sweep["neg_segment"])) and all(np.isfinite(sweep["goal_error"]))
