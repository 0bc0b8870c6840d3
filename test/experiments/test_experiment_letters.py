"""Tests of the letters experiment at a tiny size."""
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_experiments.letters import (letter_task, nearest_other_rmse, run_letters,
                                       self_crossings, trajectory_distances)


def test_letters_tiny_run_keys_and_values(tmp_path, letters_folder):
    result = run_letters(tmp_path, seed=0, repeats=2, letters=("B", "E"), plot=False)
    on_disk = json.loads((tmp_path / "letters.json").read_text())
    assert on_disk == result
    assert result["name"] == "letters" and result["repeats"] == 2
    assert len(result["table"]["rows"]) == 2
    for letter in ("B", "E"):
        per = result["per_letter"][letter]
        for key in ("neg", "neg_segment", "pos", "pos_nearest"):
            d = per["distances"][key]
            assert d["lambda0"]["n"] == d["chosen"]["n"] == 2
            assert 0 < d["lambda0"]["mean"] < per["size"]
            assert len(per["raw"]["chosen"][key]) == 2
        assert sum(per["pattern_sizes"]) == 2 and per["n_patterns"] >= 1
        assert len(per["negatives"]) == 2
    # the sanity check: at lambda > 0 the recovered letter is farther from the
    # negatives (over their deformed segments) than at lambda = 0, for the default seed
    b = result["per_letter"]["B"]["distances"]["neg_segment"]
    assert b["chosen"]["mean"] > b["lambda0"]["mean"]


def test_letters_figures_are_written(tmp_path, letters_folder):
    result = run_letters(tmp_path, seed=1, repeats=2, letters=("T",), n_components=4)
    assert "letters_overview.png" in result["figures"]
    assert "letters_T_gmm.png" in result["figures"]
    assert any(f.startswith("letters_T_pattern") for f in result["figures"])
    for f in result["figures"]:
        assert (tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_trajectory_distances_zero_on_a_negative(letters_folder):
    task = letter_task("Q", seed=0)
    neg = task["negatives"][0][1]
    d = trajectory_distances(neg, task)
    # distance to that negative is 0, so the mean over the two is half the other's
    other = task["negatives"][1][1]
    mask = task["masks"][1]
    expected = 0.5 * np.sqrt(np.mean(np.sum((neg - other) ** 2, axis=1)[mask]))
    np.testing.assert_allclose(d["neg_segment"], expected, rtol=1e-12)
    np.testing.assert_allclose(trajectory_distances(task["positives"][3][1], task)["pos_nearest"],
                               0.0, atol=1e-12)


def test_letters_results_do_not_depend_on_jobs(tmp_path, letters_folder):
    kw = dict(seed=3, repeats=2, letters=("X",), n_components=4, plot=False)
    a = run_letters(tmp_path / "a", n_jobs=1, **kw)
    b = run_letters(tmp_path / "b", n_jobs=2, **kw)
    assert a["per_letter"]["X"]["raw"] == b["per_letter"]["X"]["raw"]


def _crossings_by_loops(path):
    """Independent reference: a pairwise loop with the orientation test."""
    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    n, count = len(path) - 1, 0
    for i in range(n):
        for j in range(i + 2, n):
            a, b, c, d = path[i], path[i + 1], path[j], path[j + 1]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                count += 1
    return count


def test_self_crossings_closed_forms():
    t = np.linspace(0.0, 2 * np.pi, 301)[:-1]
    circle = np.column_stack([np.cos(t), np.sin(t)])
    u = t + 0.5                        # passes the double point (0, 0) at u = pi and u = 2 pi
    eight = np.column_stack([np.sin(u), np.sin(u) * np.cos(u)])     # lemniscate of Gerono
    k = np.arange(6) * 2 % 5                            # pentagram: every second vertex
    star = np.column_stack([np.cos(2 * np.pi * k / 5), np.sin(2 * np.pi * k / 5)])
    assert self_crossings(circle) == 0
    assert self_crossings(eight) == _crossings_by_loops(eight) == 1
    assert self_crossings(star) == _crossings_by_loops(star) == 5


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.floats(1e-3, 1e3), st.floats(-np.pi, np.pi))
def test_self_crossings_match_the_loop_reference_and_similarity_invariant(seed, scale, angle):
    path = np.random.default_rng(seed).normal(size=(12, 2))
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    n = self_crossings(path)
    assert n == _crossings_by_loops(path)
    assert self_crossings(scale * path @ rot.T + [3.0, -2.0]) == n


def test_letters_shape_criteria_and_repeats_vary_the_negatives(tmp_path, letters_folder):
    result = run_letters(tmp_path, seed=0, repeats=3, letters=("E",), n_components=6,
                         plot=False)
    per = result["per_letter"]["E"]
    shape = per["shape"]
    task = letter_task("E", seed=0)
    assert shape["positives_nearest_other_rmse"] == pytest.approx(nearest_other_rmse(task))
    assert shape["positive_crossings"] == [self_crossings(p) for _, p in task["positives"]]
    assert len(shape["crossings_chosen"]) == 3
    ratio = np.mean(per["raw"]["chosen"]["pos_nearest"]) / shape["positives_nearest_other_rmse"]
    assert shape["rmse_ratio_chosen"] == pytest.approx(ratio)
    assert set(per["criteria"]) == {"moves_away", "shape_kept", "no_new_crossings"}
    # each repeat has its own negatives: their distances differ between repeats
    assert len(set(per["raw"]["lambda0"]["neg_segment"])) == 3
    a = letter_task("E", seed=0, repeat=1)["negatives"][0][1]
    b = letter_task("E", seed=0, repeat=2)["negatives"][0][1]
    assert not np.allclose(a, b)
