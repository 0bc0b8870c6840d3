"""Stored contacts carried over to another request's plan (pndmp_core.dagger._transfer)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pndmp_core.dagger import StoredContacts, constraints_for_plan


def _line(n=50):
    return np.c_[np.linspace(0.0, 1.0, n), np.zeros(n), np.zeros(n)]


def test_a_contact_maps_to_the_nearest_sample_pushing_away_from_the_obstacle():
    p0 = _line()
    # the tip touched at x = 0.5, 1 mm to +y of this plan; the obstacle is on the +y side
    contacts = StoredContacts([[0.5, 0.001, 0.0]], [[0.0, 1.0, 0.0]], [0.004], margin=0.003)
    c = constraints_for_plan(p0, contacts, radius=0.05, need_factor=1.0)
    assert len(c) == 1 and c.index[0] == np.argmin(np.abs(p0[:, 0] - 0.5))
    np.testing.assert_allclose(c.away[0], [0.0, -1.0, 0.0])          # away from the obstacle
    np.testing.assert_allclose(c.need[0], 0.004 + 0.003 - 0.001, atol=1e-12)


def test_the_need_follows_the_depth_along_the_normal():
    p0 = _line()
    for offset in (0.0, 0.002, -0.002):              # the plan deeper (+) or shallower (-)
        tip = [0.5, 0.0 + offset, 0.0]               # tip above/below the plan's sample
        contacts = StoredContacts([tip], [[0.0, 1.0, 0.0]], [0.005], margin=0.001)
        c = constraints_for_plan(p0, contacts, radius=0.05, need_factor=1.2)
        # p0's sample is at y = 0; along +y (the normal) it is -offset deeper than the tip
        np.testing.assert_allclose(c.need, [1.2 * (0.005 + 0.001 - offset)], atol=1e-12)
        slack = c.slack(p0)
        np.testing.assert_allclose(slack, -c.need)                  # p0 itself violates it


def test_far_and_cleared_contacts_do_not_constrain():
    p0 = _line()
    far = StoredContacts([[0.5, 0.5, 0.0]], [[0.0, -1.0, 0.0]], [0.01])
    assert len(constraints_for_plan(p0, far, radius=0.05)) == 0
    # the request passes 2 cm farther from the obstacle than the failed tip: already clear
    cleared = StoredContacts([[0.5, 0.02, 0.0]], [[0.0, 1.0, 0.0]], [0.005], margin=0.003)
    assert len(constraints_for_plan(p0, cleared, radius=0.05)) == 0
    assert len(constraints_for_plan(p0, StoredContacts(np.zeros((0, 3)), np.zeros((0, 3)),
                                                       []), radius=1.0)) == 0


def test_json_round_trip_and_bad_input():
    contacts = StoredContacts([[0.1, 0.2, 0.3]], [[0.0, 0.0, 2.0]], [0.001], margin=0.002)
    back = StoredContacts.from_json(contacts.to_json())
    np.testing.assert_allclose(back.normals, [[0.0, 0.0, 1.0]])       # normalised
    assert back.margin == 0.002 and len(back) == 1
    with pytest.raises(ValueError, match="normals must be finite and non-zero"):
        StoredContacts([[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [0.001])
    with pytest.raises(ValueError, match="depths must be non-negative"):
        StoredContacts([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [-0.001])
    with pytest.raises(ValueError, match="constraints must have tips, normals and depths"):
        StoredContacts.from_json({"tips": []})


def test_a_normal_along_the_motion_pushes_across_the_path_with_its_region():
    """A hand sliding past an edge reports normals along the motion: such a contact says
    nothing about the side; it follows the region's direction across the path (as the loop's
    ``side_across`` rule), not its raw normal (which asks for a move along the path)."""
    p0 = _line(101)
    tips = [[0.50, 0.0, 0.0], [0.52, 0.0, 0.0]]
    normals = [[0.0, 1.0, 0.0], [0.95, 0.3, 0.0]]       # the second: mostly along +x
    c = constraints_for_plan(p0, StoredContacts(tips, normals, [0.004, 0.002]), radius=0.05,
                             need_factor=1.0)
    np.testing.assert_allclose(c.away, [[0.0, -1.0, 0.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(c.need, [0.004, 0.002], atol=1e-12)
    # the rule of before (raw normals as away directions) asked the along-path move
    moved = p0.copy()
    moved[:, 1] -= 0.005                                  # 5 mm away from the obstacle
    assert np.all(c.slack(moved) > 0)


def test_regions_apart_keep_their_own_sides_and_a_blind_region_its_across_part():
    p0 = _line(201)
    tips = [[0.2, 0.0, 0.0], [0.8, 0.0, 0.0]]           # 120 samples apart: two regions
    normals = [[0.0, 1.0, 0.0], [0.9, 0.0, -0.436]]      # the second says the side weakly
    c = constraints_for_plan(p0, StoredContacts(tips, normals, [0.003, 0.003]), radius=0.05,
                             window=30)
    np.testing.assert_allclose(c.away[0], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(c.away[1], [0.0, 0.0, 1.0], atol=1e-12)   # across, unit
    # one window wide enough to merge them: one direction, the sided contact's
    merged = constraints_for_plan(p0, StoredContacts(tips, normals, [0.003, 0.003]),
                                  radius=0.05, window=200)
    np.testing.assert_allclose(merged.away, [[0.0, -1.0, 0.0]] * 2, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 12), st.floats(0.0, 1.0))
def test_away_directions_are_unit_and_across_the_path(seed, m, side_across):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 120)
    p0 = np.c_[t, 0.1 * np.sin(3 * t), 0.05 * t ** 2]
    idx = rng.integers(1, 110) + rng.integers(0, 10, m)     # one region, 10 samples long
    tips = p0[idx] + rng.normal(0, 1e-3, (m, 3))
    normals = rng.normal(size=3) + 0.3 * rng.normal(size=(m, 3))   # one obstacle's face(s)
    c = constraints_for_plan(p0, StoredContacts(tips, normals, rng.uniform(0, 0.01, m),
                                                margin=0.002),
                             radius=0.05, side_across=side_across)
    assert 0 < len(c) <= m
    np.testing.assert_allclose(np.linalg.norm(c.away, axis=1), 1.0, atol=1e-9)
    tangent = p0[np.minimum(c.index + 1, 119)] - p0[np.maximum(c.index - 1, 0)]
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # across the tangent at its own sample (up to the turn of the path within the region)
    assert np.all(np.abs(np.sum(c.away * tangent, axis=1)) < 0.1)
    assert len(np.unique(np.round(c.away, 12), axis=0)) == 1       # one region, one side
    assert np.all(c.need > 0)
