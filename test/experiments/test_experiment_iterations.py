"""Tests of the iterations experiment at a tiny size."""
from pndmp_experiments.iterations import run_iterations


def test_iterations_tiny_run(tmp_path, letters_folder):
    result = run_iterations(tmp_path, seed=0, repeats=2, letters=("E",), n_components=4,
                            max_iter=50, plot=False)
    assert (tmp_path / "iterations.json").exists()
    columns = result["table"]["columns"]
    assert columns[:3] == ["letter", "EM iter", "PNEM iter"]
    rows = {r[0]: dict(zip(columns, r)) for r in result["table"]["rows"]}
    assert set(rows) == {"E", "all"}
    e = rows["E"]
    assert 1 <= e["EM iter"] <= 50 and 0 <= e["PNEM iter"] <= 50
    assert 0 <= e["PNEM stalled"] + e["PNEM max_iter"] <= 2
    assert 0 <= e["PNKmeans cycles"] <= 2 and e["Kmeans iter"] >= 1
    per = result["per_letter"]["E"]
    # every PNEM run either converged, stalled or ran out of iterations
    assert per["pnem_converged"] + per["pnem_stalled"] + per["pnem_max_iter"] == 2
    assert per["em_converged"] + per["em_max_iter"] == 2
    assert rows["all"]["EM iter"] == e["EM iter"]
