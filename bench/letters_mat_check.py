"""Check PbDlib's 2D letters ``.mat`` files against the pinned sha256 table and the ``.npz``.

    python bench/letters_mat_check.py --mat-dir /tmp/pbdlib/pbdlib/data/2Dletters

For each of the 26 letters: the file's sha256 equals ``LETTERS_SHA256`` and
``convert_letter_mat`` gives exactly the arrays of the letters folder's ``.npz`` (``letters_dir``:
``../shared`` or the cache). Prints one row per letter; exits 1 on any mismatch. A check run by
hand where the ``.mat`` files are at hand (the suite has no network), not a test.
"""
import argparse
import hashlib
import os
import sys

import numpy as np

from pndmp_core.datasets import letters_dir
from pndmp_core.datasets._download import LETTERS_SHA256, convert_letter_mat


def build_parser():
    """The command line: ``--mat-dir``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mat-dir", required=True, help="folder of the 26 <L>.mat files")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    folder = letters_dir(download_if_missing=False)
    bad = 0
    print(f"{'letter':<6} | {'sha256':<8} | {'arrays equal':<12}")
    for name, sha in LETTERS_SHA256.items():
        path = os.path.join(args.mat_dir, f"{name}.mat")
        with open(path, "rb") as fh:
            sha_ok = hashlib.sha256(fh.read()).hexdigest() == sha
        arrays = convert_letter_mat(path)
        with np.load(os.path.join(folder, f"{name}.npz")) as ref:
            equal = sorted(ref.files) == sorted(arrays) and all(
                arrays[k].dtype == ref[k].dtype and np.array_equal(arrays[k], ref[k])
                for k in ref.files)
        bad += not (sha_ok and equal)
        print(f"{name:<6} | {'ok' if sha_ok else 'DIFFERS':<8} | {'yes' if equal else 'NO':<12}")
    print(f"{26 - bad} of 26 letters match")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
