"""Tests of the reversibility and continuity experiments at a tiny size."""
import numpy as np

from pndmp_experiments.continuity import run_continuity
from pndmp_experiments.reversibility import affine_copies, run_reversibility


def test_affine_copies_hit_their_starts_and_goals():
    base = np.column_stack([np.linspace(0, 1, 20), np.sin(np.linspace(0, 3, 20)) + 2])
    starts = np.array([[1.0, 1.0], [-2.0, 0.5]])
    goals = np.array([[3.0, 5.0], [0.0, -1.0]])
    out = affine_copies(base, starts, goals)
    np.testing.assert_allclose(out[:, 0], starts)
    np.testing.assert_allclose(out[:, -1], goals)
    # per-dimension affine: the normalised profiles are the base's
    prof = (out - out[:, :1]) / (out[:, -1:] - out[:, :1])
    ref = (base - base[0]) / (base[-1] - base[0])
    np.testing.assert_allclose(prof, np.broadcast_to(ref, prof.shape), atol=1e-12)


def test_reversibility_scaling_on_recovers_its_demonstrations_better(tmp_path):
    result = run_reversibility(tmp_path, seed=0, n_pairs=4, plot=False)
    on = result["settings"]["classic DMP (scaling on)"]
    off = result["settings"]["GMR-DMP (scaling off)"]
    assert on["scaled_dims"] == [True, True] and off["scaled_dims"] == [False, False]
    # docs/method.md, 8.3: amplitude scaling is reversible on affine copies, GMR-DMP is not
    assert on["error_mean"] < off["error_mean"]
    assert len(on["errors"]) == 4


def test_continuity_scaling_mirrors_the_shape(tmp_path):
    result = run_continuity(tmp_path, seed=0, n_targets=9, plot=False)
    on = result["settings"]["classic DMP (scaling on)"]
    off = result["settings"]["GMR-DMP (scaling off)"]
    # the sweep crosses g_x = y0_x: scaling flips the shape's side, GMR-DMP keeps it
    assert on["mirrored"] and not off["mirrored"]
    for r in (on, off):
        assert len(r["jumps"]) == 8 and np.isfinite(r["max_jump"]) and r["max_jump"] > 0
