"""Tests of the letters experiment at a tiny size."""
import json

import numpy as np

from pndmp_experiments.letters import letter_task, run_letters, trajectory_distances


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
