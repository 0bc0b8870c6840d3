"""Inverse kinematics along a path: round trip, limits, warm start, the unreachable-waypoint
error, joint states, velocities, another chain, bad inputs, and properties."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from kin_helpers import REST, mixed_joints, urdf_text
from scipy.spatial.transform import Rotation

from pndmp_kinematics import (KinematicChain, UnreachableWaypointError, joint_velocities,
                              quaternion_angle, solve_path)

MM, DEG = 1e-3, math.radians(1.0)


def reach_path(chain, n=200, turn=0.8, start=REST):
    """The benchmark's path: 0.25 m forward, 0.3 m arc sideways, 0.2 m down, yaw turn."""
    p0, o0 = chain.forward(start)
    s = np.linspace(0.0, 1.0, n)
    positions = p0 + np.stack([0.25 * s, 0.3 * np.sin(np.pi * s), -0.2 * s], axis=1)
    orientations = (Rotation.from_rotvec(np.outer(s, [0.0, 0.0, turn]))
                    * Rotation.from_quat(o0)).as_quat()
    return positions, orientations, np.linspace(0.0, 4.0, n)


def assert_reaches(chain, result, positions, orientations, tol_mm=0.1, tol_deg=0.1):
    """FK of the answer, computed afresh, hits every target."""
    pos, quat = chain.forward(result.positions)
    assert np.linalg.norm(pos - positions, axis=1).max() < tol_mm * MM
    assert quaternion_angle(quat, orientations).max() < tol_deg * DEG


def test_round_trip_of_a_200_waypoint_path(panda):
    P, Ori, t = reach_path(panda)
    res = panda.inverse_path(P, Ori, REST, times=t)
    assert res.success and res.reached.all()
    assert res.positions.shape == (200, 7) and res.velocities.shape == (200, 7)
    assert res.joint_names == panda.joint_names
    assert_reaches(panda, res, P, Ori, tol_mm=0.01, tol_deg=0.01)
    assert res.position_error.max() <= 1e-5 and res.orientation_error.max() <= 1e-4
    # one branch: no joint jumps between neighbouring waypoints
    assert np.abs(np.diff(res.positions, axis=0)).max() < 0.05
    assert np.all(panda.within_limits(res.positions))


def test_function_and_method_agree(panda):
    P, Ori, _ = reach_path(panda, n=20)
    a = panda.inverse_path(P, Ori, REST)
    b = solve_path(panda, P, Ori, REST)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.velocities is None and a.times is None


def test_one_orientation_for_all_waypoints(panda):
    P, Ori, _ = reach_path(panda, n=30, turn=0.0)
    res = panda.inverse_path(P, Ori[0], REST)
    assert_reaches(panda, res, P, np.broadcast_to(Ori[0], (30, 4)))


def _narrow_wrist(panda_urdf):
    """The Panda URDF with joint 7 confined to [0.7, 0.9] rad."""
    old = ('<limit effort="12" lower="-2.9671" upper="2.9671" velocity="2.6100"/>\n  </joint>\n'
           '  <link name="panda_link8">')
    assert panda_urdf.count(old) == 1
    return panda_urdf.replace(old, old.replace('lower="-2.9671" upper="2.9671"',
                                               'lower="0.7" upper="0.9"'))


def test_limits_are_respected(panda_urdf, panda):
    """With joint 7 confined to [0.7, 0.9] rad the yaw turn cannot all go to the wrist: the
    answer stays in the limits, joint 7 rests on them and the other joints take over."""
    narrow = _narrow_wrist(panda_urdf)
    chain = KinematicChain.from_urdf(narrow, "panda_link0", "panda_grasptarget")
    assert (chain.lower[6], chain.upper[6]) == (0.7, 0.9)
    P, Ori, _ = reach_path(panda, turn=0.8)
    free = panda.inverse_path(P, Ori, REST)
    assert free.positions[:, 6].max() - free.positions[:, 6].min() > 0.3   # the wrist turns
    res = chain.inverse_path(P, Ori, REST)
    assert res.success
    assert np.all(res.positions >= chain.lower) and np.all(res.positions <= chain.upper)
    assert res.positions[:, 6].min() == 0.7 and res.positions[:, 6].max() == 0.9  # held there
    assert_reaches(chain, res, P, Ori, tol_mm=0.01, tol_deg=0.01)


def test_limits_hold_from_outside_and_at_the_edge(panda):
    """An initial state past a limit is clipped in; a path along a limit stays within it."""
    q_edge = REST.copy()
    q_edge[3] = -0.08                      # joint 4 close to its upper limit 0
    P = np.repeat(panda.forward(q_edge)[0][None], 5, axis=0)
    P[:, 0] += np.linspace(0.0, 0.04, 5)   # stretch: joint 4 would pass 0
    Ori = np.repeat(panda.forward(q_edge)[1][None], 5, axis=0)
    start = q_edge + [0, 0, 0, 0.2, 0, 0, 0]          # outside the limit
    res = panda.inverse_path(P, Ori, start, raise_unreachable=False)
    assert np.all(res.positions <= panda.upper) and np.all(res.positions >= panda.lower)


def test_warm_start_takes_fewer_steps(panda):
    P, Ori, _ = reach_path(panda)
    warm = panda.inverse_path(P, Ori, REST)
    cold = panda.inverse_path(P, Ori, REST, warm_start=False)
    assert cold.success
    assert warm.n_iter.sum() < 0.6 * cold.n_iter.sum()
    assert np.all(warm.n_iter[1:] <= 2)        # one step, and at most one polish, each
    # the given current state is used: started at the answer, the first waypoint needs none
    again = panda.inverse_path(P, Ori, warm.positions[0])
    assert again.n_iter[0] == 0
    far = panda.inverse_path(P, Ori, REST + 0.3)
    assert far.n_iter[0] >= 3 and far.success
    assert_reaches(panda, far, P, Ori, tol_mm=0.01, tol_deg=0.01)


def test_joint_state_as_initial(panda):
    P, Ori, _ = reach_path(panda, n=10)
    names = ["panda_finger_joint1"] + list(panda.joint_names[::-1])
    positions = [0.04] + list(REST[::-1])
    a = panda.inverse_path(P, Ori, (names, positions))
    b = panda.inverse_path(P, Ori, REST)
    np.testing.assert_array_equal(a.positions, b.positions)
    with pytest.raises(ValueError, match="missing: panda_joint1"):
        panda.inverse_path(P, Ori, (names[:-1], positions[:-1]))


def test_joint_order_of_the_chain_is_kept(panda_urdf, panda):
    rev = KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_grasptarget",
                                   joint_names=panda.joint_names[::-1])
    P, Ori, t = reach_path(panda, n=40)
    a = panda.inverse_path(P, Ori, REST, times=t)
    b = rev.inverse_path(P, Ori, REST[::-1], times=t)
    assert b.joint_names == panda.joint_names[::-1]
    np.testing.assert_allclose(b.positions, a.positions[:, ::-1], atol=1e-12)
    np.testing.assert_allclose(b.velocities, a.velocities[:, ::-1], atol=1e-9)


def test_a_chain_without_joints_has_nothing_to_solve(panda_urdf):
    chain = KinematicChain.from_urdf(panda_urdf, "panda_hand", "panda_grasptarget")
    with pytest.raises(ValueError, match="no movable joint"):
        chain.inverse_path(np.zeros((1, 3)), [0, 0, 0, 1.0], np.zeros(0))


def test_unreachable_waypoint_is_named(panda):
    P, Ori, _ = reach_path(panda)
    P[120:130, 0] += 1.0                   # 1 m further out: beyond the Panda's reach
    with pytest.raises(UnreachableWaypointError) as info:
        panda.inverse_path(P, Ori, REST)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.index == 120
    np.testing.assert_array_equal(err.unreachable, np.arange(120, 130))
    np.testing.assert_allclose(err.target_position, P[120])
    assert err.position_error > 0.3
    msg = str(err)
    assert msg.startswith("waypoint 120 of 200 is unreachable (10 of the 200 waypoints miss")
    assert f"{err.position_error * 1e3:.3f} mm" in msg
    assert f"{math.degrees(err.orientation_error):.3f} deg" in msg
    assert "allowed: 0.01 mm and 0.00573 deg" in msg
    res = err.result
    assert res.reached[:120].all() and res.reached[130:].all() and not res.reached[120:130].any()
    # the waypoints after the gap are solved again
    pos, _ = panda.forward(res.positions[130:])
    assert np.linalg.norm(pos - P[130:], axis=1).max() < 1e-5
    quiet = panda.inverse_path(P, Ori, REST, raise_unreachable=False)
    assert not quiet.success and quiet.reached.sum() == 190


def test_an_orientation_beyond_the_wrist_is_reported(panda_urdf):
    chain = KinematicChain.from_urdf(_narrow_wrist(panda_urdf), "panda_link0",
                                     "panda_grasptarget")
    p0, o0 = chain.forward(REST)
    Ori = (Rotation.from_rotvec([0, 0, 3.0]) * Rotation.from_quat(o0)).as_quat()
    with pytest.raises(UnreachableWaypointError, match=r"waypoint 0 of 1 .* deg after 100"):
        chain.inverse_path(p0[None], Ori[None], REST)


def test_velocities_are_continuous_and_match_the_path(panda):
    P, Ori, t = reach_path(panda)
    res = panda.inverse_path(P, Ori, REST, times=t)
    V = res.velocities
    dt = t[1] - t[0]
    # continuity: neighbouring velocities differ by about acceleration * dt, never a jump
    jumps = np.abs(np.diff(V, axis=0)).max()
    assert jumps < 0.02
    # derivative of the positions: central differences agree to O(dt^2)
    fd = (res.positions[2:] - res.positions[:-2]) / (2 * dt)
    assert np.abs(V[1:-1] - fd).max() < 1e-3
    # and J(q) qdot is the Cartesian velocity of the path
    J = panda.jacobian(res.positions)
    v_tip = np.einsum("nij,nj->ni", J, V)[:, :3]
    v_path = np.gradient(P, t, axis=0)
    assert np.abs(v_tip[1:-1] - v_path[1:-1]).max() < 1e-3
    clamped = panda.inverse_path(P, Ori, REST, times=t, bc_type="clamped")
    np.testing.assert_allclose(clamped.velocities[[0, -1]], 0.0, atol=1e-12)


def test_joint_velocities_edge_cases():
    q = np.array([[0.0, 1.0], [1.0, 3.0]])
    np.testing.assert_allclose(joint_velocities([0.0, 2.0], q), [[0.5, 1.0], [0.5, 1.0]])
    np.testing.assert_array_equal(joint_velocities([1.0], q[:1]), np.zeros((1, 2)))
    t = np.linspace(0, 1, 50)
    v = joint_velocities(t, np.stack([np.sin(t), t ** 3], axis=1))
    np.testing.assert_allclose(v, np.stack([np.cos(t), 3 * t ** 2], axis=1), atol=1e-4)
    with pytest.raises(ValueError, match=r"strictly increasing, got times\[1\] = 1.0 and "
                                         r"times\[2\] = 1.0"):
        joint_velocities([0.0, 1.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="bc_type must be one of 'not-a-knot'"):
        joint_velocities(t, np.zeros((50, 2)), bc_type="periodic")
    with pytest.raises(ValueError, match=r"one row per time \(50\), got 3"):
        joint_velocities(t, np.zeros((3, 2)))


def test_another_chain(tmp_path):
    """The made-up chain (prismatic and continuous joints, skewed axes): a path traced by a
    joint-space line is solved to the tolerances."""
    chain = KinematicChain.from_urdf(urdf_text(mixed_joints()), "base", "tool")
    q_a, q_b = chain.random_configurations(2, random_state=3, margin=0.05)
    Q = q_a + np.linspace(0, 1, 60)[:, None] * (q_b - q_a) * 0.3
    P, Ori = chain.forward(Q)
    res = chain.inverse_path(P, Ori, q_a)
    assert_reaches(chain, res, P, Ori, tol_mm=0.01, tol_deg=0.01)
    assert np.all(chain.within_limits(res.positions))


@pytest.mark.parametrize("kwargs,match", [
    (dict(positions=np.zeros((3, 2))), r"positions must have shape \(n_waypoints, 3\)"),
    (dict(positions=np.zeros((0, 3))), "at least 1 rows"),
    (dict(orientations=np.zeros((3, 3))), r"orientations must have shape \(3, 4\)"),
    (dict(orientations=np.zeros((3, 4))), "non-zero quaternions.*waypoint 0"),
    (dict(orientations=np.full((3, 4), np.nan)), "finite"),
    (dict(initial=np.zeros(6)), r"initial must be the current joint vector of shape \(7,\)"),
    (dict(times=[0.0, 1.0]), r"times must have one entry per waypoint \(3\), got 2"),
    (dict(times=[0.0, 2.0, 1.0]), "strictly increasing"),
    (dict(max_iter=0), r"max_iter must be in \[1, inf\), got 0"),
    (dict(position_tolerance=0.0), r"position_tolerance must be in \(0, inf\), got 0.0"),
    (dict(damping=-1.0), "damping must be in"),
    (dict(warm_start=1), "warm_start must be a bool"),
])
def test_bad_inputs(panda, kwargs, match):
    args = dict(positions=np.full((3, 3), 0.4), orientations=[1.0, 0, 0, 0], initial=REST)
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        panda.inverse_path(args.pop("positions"), args.pop("orientations"),
                           args.pop("initial"), **args)


@settings(max_examples=20)
@given(seed=st.integers(0, 2 ** 31 - 1), reach=st.floats(0.05, 0.5))
def test_property_round_trip_of_joint_space_paths(panda_urdf, seed, reach):
    """Any path the arm can trace from a random configuration is solved from there, in the
    limits, within the tolerances."""
    chain = _panda(panda_urdf)
    rng = np.random.default_rng(seed)
    q_a = chain.random_configurations(1, random_state=rng, margin=0.05)[0]
    direction = rng.normal(size=7)
    q_b = np.clip(q_a + reach * direction / np.linalg.norm(direction), chain.lower + 0.01,
                  chain.upper - 0.01)
    Q = q_a + np.linspace(0, 1, 40)[:, None] * (q_b - q_a)
    P, Ori = chain.forward(Q)
    res = chain.inverse_path(P, Ori, q_a)
    assert np.all(chain.within_limits(res.positions))
    assert_reaches(chain, res, P, Ori, tol_mm=0.01, tol_deg=0.01)


_CHAINS = {}


def _panda(text):
    if text not in _CHAINS:
        _CHAINS[text] = KinematicChain.from_urdf(text, "panda_link0", "panda_grasptarget")
    return _CHAINS[text]
