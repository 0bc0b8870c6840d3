"""PNEM's line search against the full halving scan, on every search of a real command.

Run:  .venv/bin/python bench/line_search.py [pndmp arguments]
      (default: ``demo obstacle --seed 3`` into a temporary folder; e.g. ``experiment letters
      --repeats 10 --jobs 2 --out /tmp/ls --force``)

Runs the ``pndmp`` command with every PNEM line search also done as the plain scan
``beta = 1, 1/2, ..., 2^-30`` (the first accepted wins; method 4.7), the reference, and compares
the two: the same accepted step and the same objective, or both a stall. It prints one table:
searches, how many skipped halvings, objective evaluations of each and their ratio, and the
searches where the two differ (``mismatches``, expected 0). The reference scans cost the
command the time the skip saves, so its own timings are not the library's.

It patches the private ``_BaseMixture._line_search`` of ``pndmp_core.mixture._base`` in this
process and its worker processes (fork); counts are gathered through one file per process.
"""
from __future__ import annotations

import argparse
import glob
import json
import multiprocessing.util
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_cli import main as pndmp_main  # noqa: E402
from pndmp_core.mixture import _base  # noqa: E402

DEFAULT = ["demo", "obstacle", "--seed", "3", "--out",
           os.path.join(tempfile.gettempdir(), "pndmp_line_search_demo"), "--force"]
_KEYS = ("searches", "skipped", "evaluations", "reference_evaluations", "mismatches")


def full_scan(U, V, negative_weight, state, new_params, stacked=None):
    """The reference: (candidate, beta, evaluations after the full step)."""
    cand = _base._evaluate(U, V, new_params, negative_weight, stacked)
    for j in range(1, _base.MIN_EXPONENT + 1):
        if _base._accepts(state.objective, cand.objective):
            return cand, 2.0 ** -(j - 1), j - 1
        cand = _base._evaluate(U, V, _base._blend(state.params, new_params, 2.0 ** -j),
                               negative_weight, stacked)
    return cand, 2.0 ** -_base.MIN_EXPONENT, _base.MIN_EXPONENT


class _Counter:
    def __init__(self, folder):
        self.folder = folder
        self.pid = None
        self.counts = None

    def _file(self):
        return os.path.join(self.folder, f"{os.getpid()}.json")

    def dump(self):
        with open(self._file(), "w") as f:
            json.dump(self.counts, f)

    def add(self, tries, reference_tries, same):
        if self.pid != os.getpid():          # a new (forked) process: its own counts
            self.pid = os.getpid()
            self.counts = dict.fromkeys(_KEYS, 0)
            multiprocessing.util.Finalize(None, self.dump, exitpriority=10)
        c = self.counts
        c["searches"] += 1
        c["skipped"] += int(tries < reference_tries)
        c["evaluations"] += 1 + tries
        c["reference_evaluations"] += 1 + reference_tries
        c["mismatches"] += int(not same)
        if not same or c["searches"] % 200 == 0:
            self.dump()


def build_parser():
    """Return the command line of this check (importable, so the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pndmp_args", nargs=argparse.REMAINDER,
                        help="arguments of the pndmp command to run (default: "
                             f"{' '.join(DEFAULT[:3])})")
    return parser


def main(argv=None):
    argv = build_parser().parse_args(argv).pndmp_args or DEFAULT
    folder = tempfile.mkdtemp(prefix="pndmp_line_search_")
    counter = _Counter(folder)
    ours = _base._BaseMixture._line_search

    def checked(self, U, V, negative_weight, state, new_params, stacked=None):
        cand, beta, tries = ours(self, U, V, negative_weight, state, new_params, stacked)
        ref, ref_beta, ref_tries = full_scan(U, V, negative_weight, state, new_params, stacked)
        accepted = _base._accepts(state.objective, cand.objective)
        same = (accepted == _base._accepts(state.objective, ref.objective)
                and cand.objective == ref.objective and beta == ref_beta)
        if not same:
            print(f"MISMATCH: ours beta {beta:g} L {cand.objective!r}, full scan beta "
                  f"{ref_beta:g} L {ref.objective!r}", file=sys.stderr, flush=True)
        counter.add(tries, ref_tries, same)
        return cand, beta, tries

    _base._BaseMixture._line_search = checked
    try:
        status = pndmp_main(argv)
    finally:
        _base._BaseMixture._line_search = ours
        if counter.counts is not None:
            counter.dump()
    total = dict.fromkeys(_KEYS, 0)
    for path in glob.glob(os.path.join(folder, "*.json")):
        with open(path) as f:
            for k, v in json.load(f).items():
                total[k] += v
    ratio = total["evaluations"] / max(total["reference_evaluations"], 1)
    print(f"\nline search vs full scan, over `pndmp {' '.join(argv)}`:")
    print("| searches | with skipped halvings | evaluations | full-scan evaluations | ratio "
          "| mismatches |")
    print("| --- | --- | --- | --- | --- | --- |")
    print(f"| {total['searches']} | {total['skipped']} | {total['evaluations']} | "
          f"{total['reference_evaluations']} | {ratio:.3f} | {total['mismatches']} |")
    return 1 if total["mismatches"] else status


if __name__ == "__main__":
    sys.exit(main())
