"""Download a data set into the cache (third-party data, never shipped with pndmp).

    pndmp data letters [--data-home DIR] [--url URL] [--quiet] [--if-missing]

letters: the 26 2D letters of PbDlib (3.2 MB), read from github.com/Tadinu/pbdlib-python at a
pinned commit; each .mat file is checked against its sha256 and converted to
DIR/2Dletters/<L>.npz (DIR: --data-home, else $PNDMP_DATA_HOME, else ~/.cache/pndmp). Letters
already in the cache are not downloaded again. --url reads the .mat files from a mirror or
from a local folder (file:///absolute/path/); they must still match the sha256 table. The
folder is printed on stdout, the progress on stderr. --if-missing downloads nothing when
load_letters already finds the letters (``$PNDMP_LETTERS_DIR``, ``../shared``, the cache) and
says where (what ``make demo`` runs).
"""
from __future__ import annotations

from pathlib import Path


def add_arguments(parser):
    """Add the data command's arguments to ``parser``."""
    sub = parser.add_subparsers(dest="data_command", metavar="DATASET")
    help_text = "download the 2D letters (PbDlib) into the cache"
    p = sub.add_parser("letters", help=help_text, description=help_text)
    p.add_argument("--data-home", type=Path, default=None,
                   help="cache parent folder (default: $PNDMP_DATA_HOME or ~/.cache/pndmp)")
    p.add_argument("--url", default=None,
                   help="folder URL of the .mat files (default: $PNDMP_LETTERS_URL or the "
                        "pinned PbDlib commit on raw.githubusercontent.com)")
    p.add_argument("--quiet", dest="data_quiet", action="store_true",
                   help="no progress lines")
    p.add_argument("--if-missing", action="store_true",
                   help="download only when load_letters does not find the letters already")
    parser.set_defaults(_data_parser=parser)


def fetch(data_home=None, url=None, quiet=False):
    """Fetch the letters into the cache; return ``{"path", "count", "resolved"}``.

    ``resolved`` is the folder :func:`pndmp_core.datasets.load_letters` reads (the cache, or
    a folder that comes before it in the resolution order).
    """
    from pndmp_core.datasets import fetch_letters, letters_dir

    path = fetch_letters(data_home=data_home, base_url=url, quiet=quiet)
    resolved = letters_dir(data_home=data_home, download_if_missing=False)
    return {"path": str(path), "count": len(list(path.glob("*.npz"))),
            "resolved": str(resolved)}


def main(args) -> int:
    if getattr(args, "data_command", None) is None:
        args._data_parser.print_help()
        return 2
    if args.if_missing:
        from pndmp_core.datasets import letters_dir

        try:
            found = letters_dir(data_home=args.data_home, download_if_missing=False)
        except FileNotFoundError:
            found = None
        if found is not None:
            print(f"2D letters: found in {found}, nothing downloaded")
            return 0
    result = fetch(args.data_home, args.url, quiet=args.quiet or args.data_quiet)
    print(f"2D letters: {result['count']} files in {result['path']}")
    if Path(result["resolved"]) != Path(result["path"]):
        print(f"(load_letters reads {result['resolved']} first)")
    return 0
