"""The letters demo (pndmp_experiments.letters_demo) and its CLI command."""
import json

from pndmp_experiments.letters_demo import letters_demo
from pndmp_experiments.letters import letter_task


def test_letters_demo_moves_away_from_the_negatives(tmp_path, letters_folder):
    result = letters_demo(tmp_path, seed=0, plot=False)
    saved = json.loads((tmp_path / "letters_demo.json").read_text())
    assert saved["rows"] == result["rows"]
    rows = {r["negative_weight"]: r for r in result["rows"]}
    assert set(rows) == {0.0, 0.5, 1.0}
    # default seed: the recovered letter moves away from the negatives' deformed segments as
    # the negative weight grows, while the goal is still reached (settled rollout)
    assert rows[0.5]["distance_to_negatives"] > rows[0.0]["distance_to_negatives"]
    assert rows[1.0]["distance_to_negatives"] > rows[0.5]["distance_to_negatives"]
    extent = letter_task("B")["size"]
    assert all(r["goal_error"] < 1e-3 * extent for r in result["rows"])
    assert result["path_negative_weights"][0] == 0.0
