"""Stored contacts carried over to another request's plan (pndmp_core.dagger._transfer)."""
import numpy as np
import pytest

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
