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
                        help="2D letters folder (default: $PNDMP_LETTERS_DIR or "
                             "../shared/data/2Dletters beside the repository)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="worker processes for letters and iterations (default: 1)")
    parser.add_argument("--vary", choices=("negatives", "init"), default="negatives",
                        help="letters: what changes between repeats, the negatives' draw or "
                             "the mixture initialisation's seed (default: negatives)")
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
    if args.jobs < 1:
        raise CLIError("--jobs must be >= 1", args.jobs)
    if not getattr(args, "verbose", False):
        for logger_name in _CHATTY:
            logging.getLogger(logger_name).setLevel(logging.WARNING)
    run = get_experiment(name)
    kwargs = dict(seed=args.seed, plot=not args.no_plot, progress=_progress_factory())
    if args.repeats is not None:
        kwargs["repeats"] = args.repeats
    if name in ("letters", "iterations", "extrapolation", "baseline", "all"):
        kwargs["data_dir"] = args.data_dir
    if name in ("letters", "iterations", "all"):
        kwargs["n_jobs"] = args.jobs
    if name == "letters":
        kwargs["vary"] = args.vary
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
        print(f"results: {out / (name + '.json')}")
    return 0
