"""Reproduce an experiment of the paper: ``pndmp experiment NAME [--out DIR] [--seed N]``.

Each experiment writes PNG figures and ``NAME.json`` to DIR (default ``out/NAME``) and prints
its results table; ``pndmp experiment all`` runs every experiment into DIR/<name>/ and
writes DIR/report.md. An existing non-empty DIR is never overwritten unless ``--force`` is
given.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from pndmp_experiments import EXPERIMENTS, get_experiment
from . import CLIError

#: per-fit loggers: thousands of fits would flood stderr at INFO; shown with --verbose
_CHATTY = ("pndmp_core.mixture", "pndmp_core.extrapolation", "pndmp_core.pndmp",
           "pndmp_core.dagger")


def add_arguments(parser, cli_name="experiment"):
    """Add the experiment command's arguments to ``parser``."""
    parser.add_argument("name", choices=EXPERIMENTS + ("all",), metavar="NAME",
                        help="experiment: " + ", ".join(EXPERIMENTS + ("all",)))
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: out/NAME)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="repeats of letters/iterations (default: 100 and 50)")
    parser.add_argument("--data-dir", type=Path, default=None,
                        help="2D letters folder (default: $PNDMP_LETTERS_DIR, "
                             "../shared/data/2Dletters beside the repository, or the cache "
                             "~/.cache/pndmp/2Dletters, downloaded on first use)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="worker processes for letters, iterations, obstacles and "
                             "grasp-grid (default: 1; grasp-grid: 2)")
    parser.add_argument("--quick", action="store_true",
                        help="obstacles: smallest sizes (one case per scenario, or two)")
    parser.add_argument("--scenarios", default=None,
                        help="obstacles: comma-separated scenarios (default: all)")
    parser.add_argument("--methods", default=None,
                        help="obstacles: comma-separated methods (default: all)")
    parser.add_argument("--vary", choices=("negatives", "init"), default="negatives",
                        help="letters: what changes between repeats, the negatives' draw or "
                             "the mixture initialisation's seed (default: negatives)")
    parser.add_argument("--pairs", default="all",
                        help="grasp-grid: the (from, to) cell pairs, 'all' or e.g. '0-8,8-0' "
                             "(default: all)")
    parser.add_argument("--max-iter", type=int, default=6,
                        help="grasp-grid: maximum DAgger iterations per phase (default: 6)")
    parser.add_argument("--no-physics", action="store_true",
                        help="grasp-grid: skip the approach and the physics replay")
    parser.add_argument("--no-plot", action="store_true", help="numbers only, no figures")
    parser.add_argument("--force", action="store_true",
                        help="write into an existing non-empty output folder")


def _progress_factory():
    try:
        from tqdm import tqdm
    except ImportError:  # the ``cli`` extra is optional: no bar then
        return None

    def factory(total, desc):
        return tqdm(total=total, desc=desc, file=sys.stderr, disable=None, leave=False,
                    dynamic_ncols=True)

    return factory


def format_plain_table(table):
    """An aligned plain-text table from ``{"columns": ..., "rows": ...}``."""
    from pndmp_experiments.report import format_value

    cells = [[str(c) for c in table["columns"]]]
    cells += [[format_value(v) for v in row] for row in table["rows"]]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(args) -> int:
    """Run the experiment named in ``args``; print its table; return the exit code."""
    name = args.name
    out = args.out if args.out is not None else Path("out") / name
    if out.exists() and not out.is_dir():
        raise CLIError("output path exists and is not a folder", out)
    if out.is_dir() and any(out.iterdir()) and not args.force:
        raise CLIError("output folder exists and is not empty (use --force to write into it)",
                       out)
    if args.repeats is not None and args.repeats < 1:
        raise CLIError("--repeats must be >= 1", args.repeats)
    if args.jobs is not None and args.jobs < 1:
        raise CLIError("--jobs must be >= 1", args.jobs)
    if args.max_iter < 1:
        raise CLIError("--max-iter must be >= 1", args.max_iter)
    if not getattr(args, "verbose", False):
        for logger_name in _CHATTY:
            logging.getLogger(logger_name).setLevel(logging.WARNING)
    run = get_experiment(name)
    kwargs = dict(seed=args.seed, plot=not args.no_plot, progress=_progress_factory())
    if args.repeats is not None:
        kwargs["repeats"] = args.repeats
    if name in ("letters", "iterations", "extrapolation", "baseline", "all"):
        kwargs["data_dir"] = args.data_dir
    if name in ("letters", "iterations", "obstacles", "grasp-grid", "all") \
            and args.jobs is not None:
        kwargs["n_jobs"] = args.jobs
    if name == "letters":
        kwargs["vary"] = args.vary
    if name == "obstacles":
        kwargs["quick"] = args.quick
        if args.scenarios:
            kwargs["scenarios"] = tuple(v.strip() for v in args.scenarios.split(","))
        if args.methods:
            kwargs["methods"] = tuple(v.strip() for v in args.methods.split(","))
    elif args.quick or args.scenarios or args.methods:
        raise CLIError("--quick, --scenarios and --methods apply to obstacles only", name)
    if name == "grasp-grid":
        from pndmp_experiments.grasp_grid import parse_pairs
        try:
            kwargs["pairs"] = parse_pairs(args.pairs)
        except ValueError as exc:
            raise CLIError(str(exc).rstrip(".")) from None
        kwargs.update(max_iter=args.max_iter, physics=not args.no_physics,
                      progress=None, progress_stream=sys.stderr)
    if name == "all":
        command = f"pndmp experiment all --out {out} --seed {args.seed}"
        if args.repeats is not None:
            command += f" --repeats {args.repeats}"
        kwargs["command"] = command
    result = run(out, **kwargs)
    if name == "all":
        for exp_name, res in result["experiments"].items():
            print(f"== {exp_name} ({res.get('elapsed_s', 0.0):.1f} s)")
            print(format_plain_table(res["table"]))
            print()
        print(f"report: {result['report']}")
    else:
        print(f"== {name} ({result.get('elapsed_s', 0.0):.1f} s)")
        print(format_plain_table(result["table"]))
        if name == "obstacles":
            for note in result.get("notes", []):
                print(f"- {note}")
        if name == "grasp-grid":
            for note in result["notes"]:
                print(note)
        print(f"results: {out / (name + '.json')}")
    return 0
