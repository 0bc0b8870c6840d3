"""RViz markers of the stored demonstrations (visualization_msgs/MarkerArray), ROS-free.

One array holds, in this order:

- a ``DELETEALL`` marker, so that a display that saw an older array keeps nothing stale;
- a ``LINE_STRIP`` per stored demonstration (namespace ``demonstrations``, id = the store's
  demonstration id): positives green, negatives red, unlabelled grey, its points the stored
  points;
- a ``SPHERE_LIST`` per informative negative (namespace ``negative_displaced``, id = the
  rollout's id): the samples that the negative moves away from the executed path;
- a ``SPHERE_LIST`` per rollout with contacts (namespace ``contacts``, id = the rollout's id):
  its contact points.

Ids are the store's ids, so a demonstration keeps its marker across republishing. Every
marker is stamped 0 (RViz then draws it with the newest transform) and never expires.
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "LABEL_COLOURS", "NS_DEMONSTRATIONS", "NS_DISPLACED", "NS_CONTACTS", "LINE_WIDTH",
    "SPHERE_DIAMETER", "LINE_STRIP", "SPHERE_LIST", "ADD", "DELETEALL",
    "demonstration_markers", "displaced_part",
]

#: RGBA of a demonstration's line strip, by label (None = unlabelled).
LABEL_COLOURS = {
    "positive": (0.10, 0.75, 0.10, 1.0),
    "negative": (0.85, 0.10, 0.10, 1.0),
    None: (0.60, 0.60, 0.60, 1.0),
}
DISPLACED_COLOUR = (1.0, 0.55, 0.0, 1.0)     # orange
CONTACT_COLOUR = (1.0, 0.0, 1.0, 1.0)        # magenta

NS_DEMONSTRATIONS = "demonstrations"
NS_DISPLACED = "negative_displaced"
NS_CONTACTS = "contacts"
LINE_WIDTH = 0.004        # m
SPHERE_DIAMETER = 0.012   # m

# visualization_msgs/Marker constants (visualization_msgs/msg/Marker.msg)
LINE_STRIP = 4
SPHERE_LIST = 7
ADD = 0
DELETEALL = 3


def displaced_part(negative, undisplaced, *, tol=1e-9):
    """Return the samples of ``negative`` that differ from ``undisplaced``.

    Parameters
    ----------
    negative, undisplaced : array-like of shape (n_samples, 3)
        An informative negative and the same path without its displacement (m).
    tol : float, default=1e-9
        Smallest displacement that counts, metres.

    Returns
    -------
    points : ndarray of shape (n_displaced, 3)
    """
    negative = np.asarray(negative, dtype=float)
    undisplaced = np.asarray(undisplaced, dtype=float)
    n = min(len(negative), len(undisplaced))
    moved = np.linalg.norm(negative[:n] - undisplaced[:n], axis=1) > tol
    return negative[:n][moved]


def _points(factory, points):
    return [factory.make("geometry_msgs/msg/Point", x=float(x), y=float(y), z=float(z))
            for x, y, z in np.asarray(points, dtype=float)[:, :3].tolist()]


def _marker(factory, *, frame_id, ns, id, type, action, points, scale, colour):
    f = factory
    zero = f.make("builtin_interfaces/msg/Time", sec=0, nanosec=0)
    return f.make(
        "visualization_msgs/msg/Marker",
        header=f.make("std_msgs/msg/Header", stamp=zero, frame_id=str(frame_id)),
        ns=ns, id=int(id), type=int(type), action=int(action),
        pose=f.make("geometry_msgs/msg/Pose",
                    position=f.make("geometry_msgs/msg/Point", x=0.0, y=0.0, z=0.0),
                    orientation=f.make("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0,
                                       w=1.0)),
        scale=f.make("geometry_msgs/msg/Vector3", x=float(scale), y=float(scale),
                     z=float(scale)),
        color=f.make("std_msgs/msg/ColorRGBA", r=float(colour[0]), g=float(colour[1]),
                     b=float(colour[2]), a=float(colour[3])),
        lifetime=f.make("builtin_interfaces/msg/Duration", sec=0, nanosec=0),
        frame_locked=False, points=points, colors=[],
        texture_resource="",
        texture=f.make("sensor_msgs/msg/CompressedImage",
                       header=f.make("std_msgs/msg/Header", stamp=zero, frame_id=""),
                       format="", data=f.uint8_seq(np.zeros(0, dtype=np.uint8))),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=f.make("visualization_msgs/msg/MeshFile", filename="",
                         data=f.uint8_seq(np.zeros(0, dtype=np.uint8))),
        mesh_use_embedded_materials=False)


def demonstration_markers(factory, demos, *, displaced=None, cache=None):
    """Build the MarkerArray of ``demos`` (see the module docstring).

    Parameters
    ----------
    factory : MessageFactory
    demos : iterable of Demonstration
        Anything with ``id``, ``points`` (n_samples, 3), ``label``, ``frame_id`` and
        ``contacts`` (dicts with ``point``).
    displaced : dict or None
        ``{demonstration id: ndarray of shape (n_displaced, 3)}``, the displaced part of each
        informative negative (:func:`displaced_part`).
    cache : dict or None
        Markers built by an earlier call, keyed by what they show; a marker whose
        demonstration, label and points did not change is reused from it (and new ones are
        added to it).

    Returns
    -------
    visualization_msgs/MarkerArray
    """
    displaced = displaced or {}
    cache = {} if cache is None else cache
    f = factory

    def cached(key, build):
        marker = cache.get(key)
        if marker is None:
            marker = cache[key] = build()
        return marker

    markers = [_marker(f, frame_id="", ns="", id=0, type=LINE_STRIP, action=DELETEALL,
                       points=[], scale=0.0, colour=(0.0, 0.0, 0.0, 0.0))]
    extras = []
    for d in demos:
        points = np.asarray(d.points, dtype=float)
        markers.append(cached(
            (NS_DEMONSTRATIONS, d.id, d.label, len(points)),
            lambda d=d, points=points: _marker(
                f, frame_id=d.frame_id, ns=NS_DEMONSTRATIONS, id=d.id, type=LINE_STRIP,
                action=ADD, points=_points(f, points), scale=LINE_WIDTH,
                colour=LABEL_COLOURS.get(d.label, LABEL_COLOURS[None]))))
        spheres = ((NS_DISPLACED, displaced.get(d.id), DISPLACED_COLOUR),
                   (NS_CONTACTS, [c["point"] for c in d.contacts or ()], CONTACT_COLOUR))
        for ns, part, colour in spheres:
            if part is None or not len(part):
                continue
            part = np.asarray(part, dtype=float)
            extras.append(cached(
                (ns, d.id, part.tobytes()),
                lambda d=d, ns=ns, part=part, colour=colour: _marker(
                    f, frame_id=d.frame_id, ns=ns, id=d.id, type=SPHERE_LIST, action=ADD,
                    points=_points(f, part), scale=SPHERE_DIAMETER, colour=colour)))
    return f.make("visualization_msgs/msg/MarkerArray", markers=markers + extras)
