"""Expert demonstrations (pndmp_sim_bridge/experts.py): reproducible, smooth, collision-free."""
import numpy as np

from pndmp_sim_bridge import PandaExecutor, SimBridgeCore
from pndmp_sim_bridge.experts import (HOME_POSITION, approach_demonstrations,
                                      transfer_demonstrations)

MARGIN = 0.003     # the demos' own margins are >= 3 mm by construction


class _Plan:
    def __init__(self, t, p):
        self.t, self.position = t, p


def test_reproducible_and_seed_dependent():
    a, pa = transfer_demonstrations(4, random_state=3)
    b, pb = transfer_demonstrations(4, random_state=3)
    c, _ = transfer_demonstrations(4, random_state=4)
    assert pa == pb
    for (ta, xa), (tb, xb) in zip(a, b):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ta, tb)
    assert not np.allclose(a[0][1], c[0][1])


def test_smooth_and_at_rest_at_both_ends():
    demos, _ = transfer_demonstrations(6, random_state=0)
    demos += approach_demonstrations(4, random_state=0)[0]
    for t, x in demos:
        v = np.gradient(x, t, axis=0)
        a = np.gradient(v, t, axis=0)
        assert np.all(np.linalg.norm(v[[0, -1]], axis=1) < 1e-3)
        # Bounded acceleration (no jumps): a few m/s^2 at most for these 3-4 s motions.
        assert np.max(np.abs(a)) < 5.0
    for t, x in approach_demonstrations(4, random_state=0)[0]:
        np.testing.assert_allclose(x[0], HOME_POSITION)


def test_transfer_demonstrations_clear_the_walls(scene):
    """Played on the Panda with the bottle in hand, every demo keeps the 3 mm margin."""
    bridge = SimBridgeCore(scene)
    cfg = scene.config

    def prep(br, plan):
        scene.set_bottle([plan[0][0], plan[0][1], 0.0], 0.0)
        br.move_to(plan[0])
        br.set_fingers(cfg.bottle_radius + 0.001)

    ex = PandaExecutor(bridge, carry=True, prepare=prep, safety_margin=MARGIN)
    demos, pairs = transfer_demonstrations(8, random_state=0)
    for (t, x), pair in zip(demos, pairs):
        out = ex.execute(_Plan(t, x))
        assert out.success, (pair, out.min_clearance, out.info["contact_obstacles"])
        assert out.min_clearance >= MARGIN
        # The bottle is carried over the walls: its bottom rises above them mid-way.
        assert x[len(x) // 2, 2] - cfg.grasp_height > cfg.wall_height
