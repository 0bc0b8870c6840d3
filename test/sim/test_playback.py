"""Kinematic/physics playback, IK and collisions (pndmp_sim_bridge/_playback.py)."""
import numpy as np
import pytest

from pndmp_sim_bridge import SimBridgeCore, play_path, solve_path_ik


def _line(start, end, n=60):
    return np.linspace(start, end, n)


def _down(scene, n):
    q = scene.client.getQuaternionFromEuler((np.pi, 0, 0))
    return np.tile(q, (n, 1))


def test_path_through_wall_collides_and_above_does_not(scene):
    cfg = scene.config
    x = cfg.cell_center(4)[0]
    y_wall = cfg.box_center[1] + cfg.cell_size / 2          # the divider between cells 4 and 5
    low = cfg.wall_height - 0.03                            # fingers reach below the wall top
    high = cfg.wall_height + 0.08
    scene.reset_robot()
    through = play_path(scene, _line([x, y_wall - 0.1, low], [x, y_wall + 0.1, low]),
                        _down(scene, 60))
    assert through.collided
    assert {c.obstacle for c in through.contacts} == {"box"}
    for c in through.contacts:
        assert c.depth > 0
        assert np.linalg.norm(c.normal) == pytest.approx(1.0, abs=1e-6)
    # The first contact is the leading finger meeting the wall's -y face while moving +y: the
    # normal from the robot into the wall is +y. (Deeper in, a thin wall's penetration normal
    # may flip to the nearer exit face: only the first, shallow contact is unambiguous.)
    first = through.contacts[0]
    step = 0.2 / 59
    assert first.depth <= step + 1e-9
    assert first.normal[1] > 0.9
    assert through.min_clearance < 0
    scene.reset_robot()
    above = play_path(scene, _line([x, y_wall - 0.1, high], [x, y_wall + 0.1, high]),
                      _down(scene, 60))
    assert not above.collided
    assert above.min_clearance > 0


def test_no_stale_contacts_after_leaving_the_wall(scene):
    """A path that goes through the wall and then up: the free waypoints report no contact."""
    cfg = scene.config
    x = cfg.cell_center(4)[0]
    y_wall = cfg.box_center[1] + cfg.cell_size / 2
    # Grasp target 5 cm beside the divider: the +y finger (3.6-7 cm out) is over the wall.
    y = y_wall - 0.05
    path = _line([x, y, cfg.wall_height - 0.03], [x, y, 0.35], 40)
    scene.reset_robot()
    res = play_path(scene, path, _down(scene, 40))
    assert res.collided
    hit = np.array([c.index for c in res.contacts])
    assert hit[0] == 0
    # Independent reference: the fingers' bottom is ~0.011 m below the grasp target; once the
    # grasp target is 0.03 m above the wall top nothing can touch it.
    free = path[:, 2] > cfg.wall_height + 0.03
    assert free.any() and not np.any(np.isin(np.flatnonzero(free), hit))
    assert np.all(res.clearance[free] > 0)


def test_contact_depth_matches_closest_points_reference(scene):
    cfg = scene.config
    x = cfg.cell_center(4)[0]
    y_wall = cfg.box_center[1] + cfg.cell_size / 2
    scene.reset_robot()
    res = play_path(scene, _line([x, y_wall - 0.05, 0.11], [x, y_wall - 0.05, 0.11], 3),
                    _down(scene, 3))
    c = scene.client
    c.performCollisionDetection()
    ref = min(p[8] for p in c.getClosestPoints(scene.robot, scene.box, distance=0.05))
    assert res.collided
    assert res.contacts[-1].depth == pytest.approx(-ref, abs=1e-9)
    assert res.clearance[-1] == pytest.approx(ref, abs=1e-9)


def test_ik_joint_limits_on_random_jumps(scene):
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0.35, 0.72, 30), rng.uniform(-0.17, 0.17, 30),
                           rng.uniform(0.15, 0.45, 30)])
    scene.reset_robot()
    joints, err = solve_path_ik(scene, pts, _down(scene, 30))
    assert np.all(joints >= scene.lower) and np.all(joints <= scene.upper)
    # The arm state is restored afterwards: the home pose is unchanged.
    assert np.allclose(scene.grasp_pose()[0], [0.3, 0.0, 0.45], atol=1e-3)


def test_ik_accuracy_on_a_smooth_transfer(scene):
    """A lift-carry-lower between opposite corners of the box, 200 waypoints (the use case)."""
    cfg = scene.config
    a, b = cfg.cell_center(0), cfg.cell_center(8)
    s = np.linspace(0, 1, 200)
    xy = a + (b - a) * (3 * s**2 - 2 * s**3)[:, None]
    z = cfg.grasp_height + 0.2 * np.sin(np.pi * s)
    pts = np.column_stack([xy, z])
    scene.reset_robot()
    joints, err = solve_path_ik(scene, pts, _down(scene, 200))
    assert np.all(err < 1e-4)
    assert np.all(joints >= scene.lower) and np.all(joints <= scene.upper)
    # Finite-difference check of smoothness: no joint jumps (no IK branch flips) on the path.
    assert np.max(np.abs(np.diff(joints, axis=0))) < 0.1


def test_bridge_outcome_contract(scene):
    bridge = SimBridgeCore(scene)
    cfg = scene.config
    x = cfg.cell_center(4)[0]
    y_wall = cfg.box_center[1] + cfg.cell_size / 2
    scene.reset_robot()
    pos = _line([x, y_wall - 0.1, 0.09], [x, y_wall + 0.1, 0.09], 50)
    out = bridge.execute(np.linspace(0, 2, 50), pos)
    assert not out.success
    assert out.executed_path.shape == (50, 3) and out.times.shape == (50,)
    assert np.allclose(out.executed_path, pos, atol=1e-4)
    assert all(0 <= c.index < 50 and c.depth > 0 for c in out.contacts)
    assert out.first_contact is not None
    with pytest.raises(ValueError, match="positions must have shape"):
        bridge.execute(np.zeros(3), np.zeros((3, 2)))


def test_physics_stops_at_first_contact():
    from pndmp_sim_bridge import GraspScene
    with GraspScene(seed=0, with_bottle=False) as s:
        bridge = SimBridgeCore(s)
        cfg = s.config
        x = cfg.cell_center(4)[0]
        y_wall = cfg.box_center[1] + cfg.cell_size / 2
        bridge.move_to([x, y_wall - 0.1, 0.3])
        bridge.hold_arm()
        start = _line([x, y_wall - 0.1, 0.3], [x, y_wall - 0.1, 0.1], 30)
        across = _line([x, y_wall - 0.1, 0.1], [x, y_wall + 0.1, 0.1], 60)
        free = bridge.execute(np.arange(30) * 0.033, start, mode="physics")
        assert free.success
        hit = bridge.execute(np.arange(60) * 0.033, across, mode="physics")
        assert not hit.success
        assert hit.executed_path.shape[0] == hit.contacts[0].index + 1 < 60
        # Position control tracks the plan before the contact (docs/ARCHITECTURE.md).
        assert np.max(np.linalg.norm(free.executed_path - start, axis=1)) < 0.01
