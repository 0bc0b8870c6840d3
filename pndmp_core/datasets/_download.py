"""Download the 2D letters from PbDlib into a local cache, the way scikit-learn's ``fetch_*`` do.

The 26 files ``pbdlib/data/2Dletters/<L>.mat`` are read from the public pbdlib-python
repository at a pinned commit (:data:`LETTERS_COMMIT`), each checked against the sha256 of
:data:`LETTERS_SHA256`, converted to ``<L>.npz`` (``pos``, ``vel``, ``acc``, float64, shape
(n_demos, 2, 200)) and written atomically (a temporary file in the cache folder, then
``os.replace``) into ``<data_home>/2Dletters``. The data are third-party (PbDlib, S. Calinon,
Idiap; GPL-3.0 / MIT terms) and are never shipped with pndmp. See docs/decisions.md, "2D
letters: downloaded, pinned and checked".

Only the standard library's ``urllib`` talks to the network; a ``file://`` base URL reads a
local folder of the ``.mat`` files instead (a mirror, or files downloaded by hand).
"""
from __future__ import annotations

import contextlib
import hashlib
import http.client
import io
import logging
import os
import sys
import tempfile
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
from scipy.io import loadmat

__all__ = ["DATA_HOME_ENV", "LETTERS_BASE_URL", "LETTERS_COMMIT", "LETTERS_SHA256",
           "LETTERS_URL_ENV", "LettersDownloadError", "convert_letter_mat", "fetch_letters",
           "get_data_home", "letters_cache_dir", "missing_letters"]

logger = logging.getLogger(__name__)

LETTERS_REPOSITORY = "https://github.com/Tadinu/pbdlib-python"
"""The public repository the letters are downloaded from (a fork of PbDlib's pbdlib-python)."""

LETTERS_COMMIT = "d2462848daa6c70e2d07d6e2c292b803b8113cf0"
"""The pinned commit of :data:`LETTERS_REPOSITORY` (2020-02-25)."""

LETTERS_PATH = "pbdlib/data/2Dletters"
"""Folder of the ``.mat`` files in that repository."""

LETTERS_BASE_URL = (f"https://raw.githubusercontent.com/Tadinu/pbdlib-python/{LETTERS_COMMIT}/"
                    f"{LETTERS_PATH}/")
"""Base URL of the raw ``<L>.mat`` files at the pinned commit."""

LETTERS_URL_ENV = "PNDMP_LETTERS_URL"
"""Environment variable that replaces :data:`LETTERS_BASE_URL` (a mirror, a ``file://``
folder, a test server)."""

DATA_HOME_ENV = "PNDMP_DATA_HOME"
"""Environment variable that sets the data home (the cache's parent folder)."""

LETTERS_SUBDIR = "2Dletters"
"""Name of the letters folder inside the data home."""

LETTERS_SHA256 = {
    "A": "f8559c2ddd915b426b7fd76aab11f9323fa10e9a71fbc67c7cde646732c88750",
    "B": "6d5693143751500ffa527aafe21e8d4d6237c523b7727f43d9f4670143cc73d6",
    "C": "517dd49765e3fc80c0640a492c3cd2d81e83607c5abeafefd14d3bf7f3f4cdbb",
    "D": "dce8b02741689eca12c8b81493e41c5d17465bd91a824ae9a96794764c52c3cc",
    "E": "06a0ac8055271569340b749f00baa23f1e7c080629e9e700be87f06992183fd5",
    "F": "13803e783acc4dfefc7cf6c4dd8ce46469f09d84caf1a2aa93f7463b525a94a7",
    "G": "d8b467d0d08e1d35998cde9d3bb1b5a3f714f9d501a7358ac6995f5478b8a061",
    "H": "ec000c54f0b5a18259d58558006511e8e2fac57a1309a904ca5db431ae28d35e",
    "I": "c292a491b760ccbf1628a2c33661ca4654c0df21ae534cc87a0d5efec5aa0728",
    "J": "57786b660b2e66b9cbeba773e7c41aed10e8bf7220b6400a99e739d2db4029f8",
    "K": "6cdccef26075b95e8b9f0eb159bcbf620e64f0cfda5e4bc35000623a8ee43d78",
    "L": "ca858fc78df57c378f0022253b27912977275bfdde82c4e886fb61e1f0256d83",
    "M": "8dafce8ab30d3db594b630e1201a5f173e7555434ba3edb8d3061e1268073b6b",
    "N": "1d0ce45df943e047a84a06affa28fb405cf551293fdbbe116808ac6f6a11738f",
    "O": "3723183d22d71dfb8bbdec27bc9c12f710cfe7ac0361edf43d220f174351b720",
    "P": "372c07bfa684a3bafd18ee9d5020c1394f81c7d0673b561b55f085b19743a5af",
    "Q": "c97e9c8dbd6892dca560a25c65bf54daede2c58ba4365c9534f2a9c4978851c9",
    "R": "fb56dab7f8c0837380c75ec5f6f885b66940b81d9de48a924a4c17b5ae1b5857",
    "S": "f91278fc438c25dfdf163a1861e050798ed2d7578a7ba8dc89eab6683efad1fc",
    "T": "99955b2d9f727a09308911768e52e32b2bf96b4491dc0c27f36fea6704dd7250",
    "U": "6ad63205337cd27c37a69d477ea5a5ddf8e20043bdab20514b45a7b15934b2bb",
    "V": "8dddac610482657afe81e8f6e03cda04b22a94be36156ff0e5a43ce2b1572edb",
    "W": "b3b15b8a10168b7e33c4934475ce9f325186712549e386d55d01f474b9bc5141",
    "X": "07de84160ab0dd3014ece968f7eaf52435ca1ccf794b75fec21932264db97ec1",
    "Y": "44a94a8d3a9818db058ce4b16a13b588235a1e4785fcc875f2a172ea4347015f",
    "Z": "89bb6188411b20c4341f1219776c3f3fc6f963ab5b884589aff69f07f8ff0dd6",
}
"""sha256 of each ``<L>.mat`` at :data:`LETTERS_COMMIT` (git blobs unchanged since the files
were added in commit 198973f, 2017)."""

_CHUNK = 1 << 16


class LettersDownloadError(OSError):
    """A letters file could not be downloaded, or is not the pinned file (wrong sha256, cut
    transfer). Nothing is written to the cache for that file; the message says how to get
    the data by hand."""


def get_data_home(data_home=None):
    """The folder where pndmp caches downloaded data (it is not created here).

    Parameters
    ----------
    data_home : str or path-like, optional
        Used as is when given. Otherwise ``$PNDMP_DATA_HOME``, else
        ``$XDG_CACHE_HOME/pndmp``, else ``~/.cache/pndmp``.

    Returns
    -------
    pathlib.Path
        An absolute path (``~`` expanded).
    """
    if data_home is None:
        data_home = os.environ.get(DATA_HOME_ENV) or None
    if data_home is None:
        cache = os.environ.get("XDG_CACHE_HOME") or os.path.join("~", ".cache")
        data_home = os.path.join(cache, "pndmp")
    return Path(data_home).expanduser().absolute()


def letters_cache_dir(data_home=None):
    """The letters cache folder, ``get_data_home(data_home) / "2Dletters"`` (not created)."""
    return get_data_home(data_home) / LETTERS_SUBDIR


def missing_letters(folder, names=None):
    """The letters of ``names`` (default: the 26 of :data:`LETTERS_SHA256`) that have no
    ``<L>.npz`` file in ``folder``, in the order of ``names``."""
    folder = Path(folder)
    names = LETTERS_SHA256 if names is None else names
    return [name for name in names if not (folder / f"{name}.npz").is_file()]


def convert_letter_mat(source):
    """Convert one PbDlib 2D letters ``.mat`` file to the arrays of the ``.npz`` layout.

    Parameters
    ----------
    source : str, path-like or binary file-like
        A MATLAB file with a variable ``demos``: a 1 x N cell array of structs with fields
        ``pos``, ``vel`` and ``acc``, each (n_dims, n_steps)
        (``scipy.io.loadmat(f)['demos'][0][i]['pos'][0][0]``).

    Returns
    -------
    arrays : dict of str to ndarray
        ``pos``, ``vel``, ``acc``: float64 arrays of shape (N, n_dims, n_steps) (the letters:
        (n_demos, 2, 200), positions in the set's units, velocities per second and
        accelerations per second squared at dt = 0.01 s), values exactly those of the file.

    Raises
    ------
    ValueError
        When the file is not in that layout.
    """
    try:
        content = loadmat(source)
    except Exception as exc:  # scipy raises ValueError, TypeError, MatReadError...
        raise ValueError(f"not a MATLAB file in the 2D letters layout: {exc}") from exc
    if "demos" not in content:
        raise ValueError("the MATLAB file must hold a variable 'demos', got "
                         f"{sorted(k for k in content if not k.startswith('__'))}.")
    demos = np.asarray(content["demos"]).ravel()
    arrays = {}
    for key in ("pos", "vel", "acc"):
        try:
            rows = [np.asarray(demo[key][0][0], dtype=np.float64) for demo in demos]
        except (IndexError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"'demos' must be a cell array of structs with a field {key!r}: "
                             f"{exc}") from exc
        shapes = {row.shape for row in rows}
        if not rows or len(shapes) != 1 or len(next(iter(shapes))) != 2:
            raise ValueError(f"'demos' {key!r} must be N >= 1 arrays of one shape "
                             f"(n_dims, n_steps), got shapes {sorted(shapes)}.")
        arrays[key] = np.stack(rows)
    return arrays


def _atomic_write(path, write):
    """Write ``path`` through ``write(binary_file)`` into a temporary file of its folder, then
    ``os.replace``: the file appears whole or not at all."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _by_hand(cache):
    return (f"To get the data by hand: copy a folder of the converted letters A.npz ... Z.npz "
            f"to {cache} (or set PNDMP_LETTERS_DIR to such a folder), or download the 26 "
            f".mat files of {LETTERS_REPOSITORY}/tree/{LETTERS_COMMIT}/{LETTERS_PATH} into a "
            f"folder DIR and run `pndmp data letters --url file:///absolute/path/to/DIR/` "
            f"(checked and converted like a download).")


def _download(url, timeout, cache):
    """The bytes at ``url``; LettersDownloadError on any network error or a cut transfer."""
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response:
            expected = response.headers.get("Content-Length")
            data = bytearray()
            while True:
                chunk = response.read(_CHUNK)
                if not chunk:
                    break
                data += chunk
    except urllib.error.HTTPError as exc:
        cause = f"HTTP {exc.code} {exc.reason}"
    except urllib.error.URLError as exc:
        cause = f"{exc.reason} (offline, or the host cannot be reached)"
    except (OSError, http.client.HTTPException) as exc:   # timeouts, resets, IncompleteRead
        cause = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    else:
        if expected is not None and expected.isdigit() and len(data) != int(expected):
            cause = f"transfer interrupted: received {len(data)} of {expected} bytes"
        else:
            return bytes(data)
    raise LettersDownloadError(
        f"could not download the 2D letters file {url}: {cause}. Nothing was written for "
        f"this file. " + _by_hand(cache))


def _source_note(base_url, names):
    return (f"2D letters (PbDlib), written by pndmp_core.datasets.fetch_letters.\n"
            f"Downloaded from: {base_url}\n"
            f"Pinned upstream: {LETTERS_REPOSITORY} at commit {LETTERS_COMMIT}, "
            f"{LETTERS_PATH}/<L>.mat\n"
            f"Each .mat was checked against the sha256 table of pndmp_core/datasets/"
            f"_download.py and converted to <L>.npz: pos, vel, acc, float64, "
            f"(n_demos, 2, 200), dt = 0.01 s.\n"
            f"Letters: {' '.join(names)}\n"
            f"Third-party data (PbDlib, S. Calinon, Idiap; GPL-3.0 / MIT terms), not "
            f"relicensed by pndmp.\n")


def fetch_letters(*, data_home=None, download_if_missing=True, quiet=False, base_url=None,
                  checksums=None, timeout=30.0, stream=None):
    """Make sure the 2D letters are in the cache, downloading the missing ones; return it.

    Each missing ``<L>.npz`` of the cache folder ``<data_home>/2Dletters`` is made from
    ``<base_url><L>.mat``: downloaded with ``urllib``, its sha256 compared with ``checksums``,
    converted by :func:`convert_letter_mat` and written atomically. Files already in the
    cache are not downloaded again (no request is made when none is missing).

    Parameters
    ----------
    data_home : str or path-like, optional
        The cache's parent folder; see :func:`get_data_home` (default ``~/.cache/pndmp``).
    download_if_missing : bool, default=True
        When False, raise ``FileNotFoundError`` instead of downloading.
    quiet : bool, default=False
        When False, print one progress line per downloaded file to ``stream``.
    base_url : str, optional
        URL of the folder of the ``.mat`` files (``http(s)://`` or ``file://``). Default
        ``$PNDMP_LETTERS_URL``, else :data:`LETTERS_BASE_URL` (the pinned commit). Meant for
        mirrors and tests: the files must still match ``checksums``.
    checksums : dict of str to str, optional
        Letter name to the sha256 (hex) of its ``.mat``; its keys are the letters fetched.
        Default :data:`LETTERS_SHA256` (the 26 letters).
    timeout : float, default=30.0
        Socket timeout of each request, in seconds.
    stream : text file, optional
        Where the progress goes (default ``sys.stderr``).

    Returns
    -------
    pathlib.Path
        The cache folder, holding one ``<L>.npz`` per letter of ``checksums``.

    Raises
    ------
    LettersDownloadError
        (an ``OSError``) When a file cannot be downloaded (offline, HTTP error, interrupted
        transfer) or its sha256 differs; the message names the URL, the cause and how to get
        the data by hand. The letters converted before the failure stay in the cache.
    FileNotFoundError
        When letters are missing and ``download_if_missing`` is False.
    ValueError
        When a downloaded file with the expected sha256 is not in the letters layout (only
        possible with custom ``checksums``).
    """
    checksums = LETTERS_SHA256 if checksums is None else dict(checksums)
    cache = letters_cache_dir(data_home)
    missing = missing_letters(cache, checksums)
    if not missing:
        return cache
    if not download_if_missing:
        raise FileNotFoundError(
            f"2D letters cache {cache} lacks {len(missing)} of {len(checksums)} letters "
            f"({', '.join(missing)}) and download_if_missing is False; run "
            f"`pndmp data letters` or pndmp_core.datasets.fetch_letters() to download them.")
    if base_url is None:
        base_url = os.environ.get(LETTERS_URL_ENV) or LETTERS_BASE_URL
    base_url = base_url.rstrip("/") + "/"
    stream = sys.stderr if stream is None else stream
    cache.mkdir(parents=True, exist_ok=True)
    if not quiet:
        print(f"Downloading {len(missing)} of the 2D letters (PbDlib) from {base_url} into "
              f"{cache}", file=stream, flush=True)
    width = len(str(len(missing)))
    for count, name in enumerate(missing, start=1):
        url = f"{base_url}{name}.mat"
        data = _download(url, timeout, cache)
        digest = hashlib.sha256(data).hexdigest()
        if digest != checksums[name].lower():
            raise LettersDownloadError(
                f"sha256 of {url} is {digest}, expected {checksums[name]}: not the pinned "
                f"PbDlib file (a changed mirror or a corrupted transfer). Nothing was written for "
                f"this file. " + _by_hand(cache))
        try:
            arrays = convert_letter_mat(io.BytesIO(data))
        except ValueError as exc:
            raise ValueError(f"{url}: {exc}") from exc
        _atomic_write(cache / f"{name}.npz", lambda fh: np.savez(fh, **arrays))
        if not quiet:
            print(f"  [{count:>{width}}/{len(missing)}] {name}.mat {len(data) / 1e3:7.1f} kB, "
                  f"sha256 ok, {arrays['pos'].shape[0]} demos", file=stream, flush=True)
        logger.debug("fetched %s (%d bytes) into %s", url, len(data), cache)
    note = _source_note(base_url, sorted(checksums)).encode("utf-8")
    _atomic_write(cache / "SOURCE.txt", lambda fh: fh.write(note))
    return cache
