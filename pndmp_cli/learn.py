"""Learn a model file from recorded demonstrations in a rosbag2 (mcap or sqlite3).

    pndmp learn --bag PATH --topic /pndmp/demonstrations --out model.json
                [--labels p,p,n,...] [--negatives-topic TOPIC]
                [--n-components K] [--negative-weight L] [--seed S]

Every nav_msgs/Path message on ``--topic`` is one demonstration (bag order). ``--labels``
gives one label per message (``p``/``positive``/``1`` or ``n``/``negative``/``0``,
comma-separated); without it all are positive. Messages on ``--negatives-topic`` are
negatives. Bad messages (empty, one pose, NaN, wrong frame, decreasing stamps) are skipped
with a warning. The model file is what the trajectory server loads (``model_path``).
"""
from __future__ import annotations

import logging
import os

from . import CLIError

logger = logging.getLogger(__name__)

_POSITIVE = {"p", "positive", "1", "+", "true"}
_NEGATIVE = {"n", "negative", "0", "-", "false"}


def add_arguments(parser):
    parser.add_argument("--bag", required=True, help="rosbag2 folder (or .mcap/.db3 file)")
    parser.add_argument("--topic", default="/pndmp/demonstrations",
                        help="topic of the demonstrations (nav_msgs/msg/Path)")
    parser.add_argument("--labels", default=None,
                        help="comma-separated label per message: p/positive/1 or n/negative/0")
    parser.add_argument("--negatives-topic", default=None,
                        help="topic whose Path messages are negative demonstrations")
    parser.add_argument("--out", required=True, help="model file to write (must not exist)")
    parser.add_argument("--frame-id", default="world", help="frame the paths must be in")
    parser.add_argument("--n-components", type=int, default=4, help="mixture components")
    parser.add_argument("--negative-weight", type=float, default=0.5,
                        help="lambda used in training, in [0, 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initialisation")
    parser.add_argument("--max-poses", type=int, default=10000,
                        help="paths with more poses are skipped")


def parse_labels(text, n):
    """``"p,n,p"`` -> ``[True, False, True]``; checks the count against ``n`` messages."""
    if text is None:
        return [True] * n
    items = [s.strip().lower() for s in text.split(",") if s.strip()]
    bad = [s for s in items if s not in _POSITIVE | _NEGATIVE]
    if bad:
        raise CLIError("labels must be p/positive/1 or n/negative/0", ",".join(bad))
    if len(items) != n:
        raise CLIError(f"labels must give one label per message ({n} on the topic)",
                       f"{len(items)} labels")
    return [s in _POSITIVE for s in items]


def read_paths(bag, topics):
    """``{topic: [(bag timestamp ns, message), ...]}`` of the Path messages on ``topics``."""
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if not os.path.exists(bag):
        raise CLIError("bag not found", bag)
    out = {t: [] for t in topics}
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in out]
        for conn in connections:
            if conn.msgtype != "nav_msgs/msg/Path":
                raise CLIError(f"topic {conn.topic} must carry nav_msgs/msg/Path",
                               conn.msgtype)
        if not connections:      # (an empty selection would mean every connection)
            return out
        for conn, timestamp, raw in reader.messages(connections=connections):
            out[conn.topic].append((timestamp, reader.deserialize(raw, conn.msgtype)))
    return out


def learn_from_bag(bag, topic, *, out, labels=None, negatives_topic=None, frame_id="world",
                   n_components=4, negative_weight=0.5, seed=0, max_poses=10000):
    """Fit PNDMP on the demonstrations of a bag and save it to ``out``; returns a summary."""
    from pndmp_core.pndmp import PNDMP
    from pndmp_ros import conversions as cv
    from pndmp_ros.validation import BadInput, check_path

    if os.path.exists(out):
        raise CLIError("output exists, not overwritten", out)
    topics = [topic] + ([negatives_topic] if negatives_topic else [])
    messages = read_paths(bag, topics)
    if not messages[topic]:
        raise CLIError("no messages on the topic", f"{topic} in {bag}")
    flags = parse_labels(labels, len(messages[topic]))
    entries = [(msg, positive) for (_, msg), positive in zip(messages[topic], flags)]
    if negatives_topic:
        entries += [(msg, False) for _, msg in messages[negatives_topic]]
    positives, negatives, skipped = [], [], []
    for i, (msg, positive) in enumerate(entries):
        try:
            times, points = check_path(cv.path_to_arrays(msg, max_poses=max_poses),
                                       expected_frame=frame_id, max_poses=max_poses)
        except (BadInput, ValueError) as exc:
            logger.warning("message %d skipped: %s", i, exc)
            skipped.append({"index": i, "reason": str(exc)})
            continue
        (positives if positive else negatives).append(
            points if times is None else (times, points))
    if not positives:
        raise CLIError("no usable positive demonstration", f"{len(skipped)} skipped")
    model = PNDMP(n_components=n_components, negative_weight=negative_weight,
                  random_state=seed).fit(positives, negatives)
    folder = os.path.dirname(os.path.abspath(out))
    os.makedirs(folder, exist_ok=True)
    model.save(out)
    return {"out": out, "n_positive": len(positives), "n_negative": len(negatives),
            "skipped": skipped, "n_dims": int(model.n_dims_), "duration": model.duration_}


def main(args) -> int:
    result = learn_from_bag(args.bag, args.topic, out=args.out, labels=args.labels,
                            negatives_topic=args.negatives_topic, frame_id=args.frame_id,
                            n_components=args.n_components,
                            negative_weight=args.negative_weight, seed=args.seed,
                            max_poses=args.max_poses)
    print(f"learned from {result['n_positive']} positive and {result['n_negative']} negative "
          f"demonstrations ({len(result['skipped'])} skipped); model written to "
          f"{result['out']}")
    return 0
