"""List, export or import the demonstration store (SQLite, WAL) of the ROS collector.

    pndmp store list   [--data-dir DIR] [--json]
    pndmp store export [--data-dir DIR] --out FILE.jsonl
    pndmp store import [--data-dir DIR] FILE.jsonl

The export is one JSON object per line (points, times, frame, label, source, time of
arrival, contacts, plan); an import adds its demonstrations with new ids.
"""
from __future__ import annotations

import datetime
import json
import os

from . import CLIError

DEFAULT_DATA_DIR = "~/.ros/pndmp"


def add_arguments(parser):
    sub = parser.add_subparsers(dest="store_command", metavar="ACTION")
    for name, help_text in (("list", "list the stored demonstrations"),
                            ("export", "write every demonstration to a JSONL file"),
                            ("import", "add the demonstrations of a JSONL file")):
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--data-dir", default=DEFAULT_DATA_DIR,
                       help=f"folder of pndmp.db (default {DEFAULT_DATA_DIR})")
        if name == "list":
            p.add_argument("--json", action="store_true", help="print JSON instead of a table")
        elif name == "export":
            p.add_argument("--out", required=True, help="JSONL file to write (must not exist)")
        else:
            p.add_argument("file", help="JSONL file written by 'pndmp store export'")
    parser.set_defaults(_store_parser=parser)


def _db_path(data_dir, must_exist=True):
    from pndmp_ros.store import DB_NAME

    path = os.path.join(os.path.expanduser(data_dir), DB_NAME)
    if must_exist and not os.path.exists(path):
        raise CLIError("no demonstration store", path)
    return path


def store_summary(data_dir):
    """Rows and counts of the store in ``data_dir``, as a dict."""
    from pndmp_ros.store import DemoStore

    with DemoStore(_db_path(data_dir)) as store:
        rows = []
        for d in store.list():
            duration = None if d.times is None else float(d.times[-1] - d.times[0])
            rows.append({"id": d.id, "arrived": d.arrived, "source": d.source,
                         "label": d.label, "frame_id": d.frame_id, "n_points": len(d.points),
                         "n_dims": d.points.shape[1], "duration": duration,
                         "n_contacts": len(d.contacts)})
        model = store.latest_model()
        return {"path": store.path, "counts": store.counts(), "demonstrations": rows,
                "latest_model": None if model is None else {
                    "path": model.path, "created": model.created,
                    "n_positive": len(model.positive_ids),
                    "n_negative": len(model.negative_ids), "note": model.note}}


def export_store(data_dir, out):
    """Write every demonstration of ``data_dir`` to ``out`` (JSONL); refuses to overwrite."""
    from pndmp_ros.store import DemoStore

    if os.path.exists(out):
        raise CLIError("output exists, not overwritten", out)
    with DemoStore(_db_path(data_dir)) as store:
        tmp = f"{out}.part"
        with open(tmp, "w", encoding="utf-8") as fh:
            n = store.export_jsonl(fh)
        os.replace(tmp, out)
    return {"path": out, "count": n}


def import_store(data_dir, file):
    """Add the demonstrations of ``file`` (JSONL) to the store in ``data_dir``."""
    from pndmp_ros.store import DemoStore

    if not os.path.exists(file):
        raise CLIError("import file not found", file)
    with DemoStore(_db_path(data_dir, must_exist=False)) as store, \
            open(file, encoding="utf-8") as fh:
        ids = store.import_jsonl(fh)
        return {"path": store.path, "count": len(ids), "ids": ids, "counts": store.counts()}


def _table(summary):
    lines = [f"{'id':>5} {'arrived (UTC)':<20} {'source':<8} {'label':<9} {'frame':<8} "
             f"{'points':>6} {'dur[s]':>7} {'contacts':>8}"]
    for r in summary["demonstrations"]:
        when = datetime.datetime.fromtimestamp(r["arrived"], datetime.timezone.utc)
        dur = "-" if r["duration"] is None else f"{r['duration']:.2f}"
        lines.append(f"{r['id']:>5} {when:%Y-%m-%d %H:%M:%S} {r['source']:<8} "
                     f"{r['label'] or '-':<9} {r['frame_id']:<8} {r['n_points']:>6} "
                     f"{dur:>7} {r['n_contacts']:>8}")
    c = summary["counts"]
    lines.append(f"{c['total']} demonstrations: {c['positive']} positive, {c['negative']} "
                 f"negative, {c['unlabelled']} unlabelled ({c['operator']} operator, "
                 f"{c['rollout']} rollout) in {summary['path']}")
    return "\n".join(lines)


def main(args) -> int:
    action = getattr(args, "store_command", None)
    if action is None:
        args._store_parser.print_help()
        return 2
    if action == "list":
        summary = store_summary(args.data_dir)
        print(json.dumps(summary, indent=2) if args.json else _table(summary))
    elif action == "export":
        result = export_store(args.data_dir, args.out)
        print(f"exported {result['count']} demonstrations to {result['path']}")
    else:
        result = import_store(args.data_dir, args.file)
        print(f"imported {result['count']} demonstrations into {result['path']}")
    return 0
