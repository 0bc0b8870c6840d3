"""Tests of pndmp_core.datasets._download (fetch_letters) against a loopback HTTP server.

No test reaches the network: a ``http.server`` on 127.0.0.1 (port 0, in a thread) serves a
small ``.mat`` file written here in PbDlib's layout, with its own sha256 table.
"""
import hashlib
import http.server
import io
import os
import re
import socket
import threading

import numpy as np
import pytest
from scipy.io import savemat

from pndmp_core.datasets import (LettersDownloadError, fetch_letters, get_data_home,
                                 letters_dir, load_letters)
from pndmp_core.datasets import _download, _letters
from pndmp_core.datasets._download import (DATA_HOME_ENV, LETTERS_BASE_URL, LETTERS_COMMIT,
                                           LETTERS_SHA256, LETTERS_URL_ENV,
                                           convert_letter_mat)
from pndmp_core.datasets._letters import LETTERS_ENV


def _mat_bytes(n_demos=3, n_steps=200, seed=0):
    """A PbDlib-layout .mat (``demos``: 1 x N cell of structs pos/vel/acc, each 2 x n_steps)
    and the arrays it holds, shaped (N, 2, n_steps)."""
    rng = np.random.default_rng(seed)
    pos = np.cumsum(rng.normal(size=(n_demos, 2, n_steps)), axis=2)
    vel = np.gradient(pos, axis=2) / 0.01
    acc = np.gradient(vel, axis=2) / 0.01
    cells = np.empty((1, n_demos), dtype=object)
    for i in range(n_demos):
        cells[0, i] = {"pos": pos[i], "vel": vel[i], "acc": acc[i]}
    buf = io.BytesIO()
    savemat(buf, {"demos": cells})
    return buf.getvalue(), {"pos": pos, "vel": vel, "acc": acc}


MAT, ARRAYS = _mat_bytes()
SHA = {"B": hashlib.sha256(MAT).hexdigest()}


class _Handler(http.server.BaseHTTPRequestHandler):
    def do_GET(self):  # noqa: N802 (http.server's name)
        server = self.server
        server.requests.append(self.path)
        body = server.files.get(self.path.rsplit("/", 1)[-1])
        if body is None:
            self.send_error(404)
            return
        self.send_response(200)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        if server.truncate:                     # announce all, send half, hang up
            self.wfile.write(body[:len(body) // 2])
            self.close_connection = True
        else:
            self.wfile.write(body)

    def log_message(self, *args):
        pass


@pytest.fixture
def server():
    """A loopback server of ``{"B.mat": MAT}``: ``.url``, ``.requests``, ``.truncate``."""
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    httpd.files, httpd.requests, httpd.truncate = {"B.mat": MAT}, [], False
    httpd.url = f"http://127.0.0.1:{httpd.server_address[1]}/pbdlib/data/2Dletters/"
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.01},
                              daemon=True)
    thread.start()
    yield httpd
    httpd.shutdown()
    httpd.server_close()
    thread.join()


@pytest.fixture
def closed_port_url():
    """The URL of a loopback port nothing listens on."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    return f"http://127.0.0.1:{port}/"


def _files(folder):
    return sorted(os.listdir(folder)) if folder.exists() else []


def test_fetch_writes_the_converted_npz_and_prints_progress(server, tmp_path, capsys):
    cache = fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA)
    assert cache == tmp_path / "2Dletters"
    assert _files(cache) == ["B.npz", "SOURCE.txt"]
    with np.load(cache / "B.npz") as data:
        assert sorted(data.files) == ["acc", "pos", "vel"]
        for key, expected in ARRAYS.items():
            assert data[key].dtype == np.float64 and data[key].shape == (3, 2, 200)
            np.testing.assert_array_equal(data[key], expected)
    assert server.requests == ["/pbdlib/data/2Dletters/B.mat"]
    err = capsys.readouterr().err
    assert f"from {server.url} into {cache}" in err
    assert re.search(r"\[1/1\] B\.mat +\d+\.\d kB, sha256 ok, 3 demos", err), err
    assert LETTERS_COMMIT in (cache / "SOURCE.txt").read_text()


def test_a_second_call_does_not_download_again(server, tmp_path, capsys):
    fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA, quiet=True)
    again = fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA)
    assert again == tmp_path / "2Dletters"
    assert len(server.requests) == 1
    assert capsys.readouterr().err == ""      # quiet, then nothing to do


def test_wrong_sha256_raises_and_writes_nothing(server, tmp_path):
    with pytest.raises(LettersDownloadError, match=re.escape(
            f"sha256 of {server.url}B.mat is {SHA['B']}, expected {'0' * 64}: not the pinned "
            f"PbDlib file")) as info:
        fetch_letters(data_home=tmp_path, base_url=server.url, checksums={"B": "0" * 64},
                      quiet=True)
    assert isinstance(info.value, OSError)
    assert _files(tmp_path / "2Dletters") == []


def test_server_down_names_the_url_the_cause_and_the_way_out(closed_port_url, tmp_path):
    with pytest.raises(LettersDownloadError) as info:
        fetch_letters(data_home=tmp_path, base_url=closed_port_url, checksums=SHA, quiet=True)
    message = str(info.value)
    assert message.startswith(f"could not download the 2D letters file {closed_port_url}B.mat: ")
    assert "refused" in message.lower()
    cache = tmp_path / "2Dletters"
    assert f"to {cache} (or set PNDMP_LETTERS_DIR to such a folder)" in message
    assert "pndmp data letters --url file:///" in message
    assert f"pbdlib-python/tree/{LETTERS_COMMIT}/pbdlib/data/2Dletters" in message
    assert _files(cache) == []


def test_an_interrupted_transfer_leaves_no_file(server, tmp_path):
    server.truncate = True
    with pytest.raises(LettersDownloadError, match=re.escape(
            f"transfer interrupted: received {len(MAT) // 2} of {len(MAT)} bytes")):
        fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA, quiet=True)
    assert _files(tmp_path / "2Dletters") == []


def test_http_error_is_reported(server, tmp_path):
    with pytest.raises(LettersDownloadError, match=re.escape(f"{server.url}Q.mat: HTTP 404")):
        fetch_letters(data_home=tmp_path, base_url=server.url, checksums={"Q": SHA["B"]},
                      quiet=True)


def test_a_crash_while_writing_leaves_no_file(server, tmp_path, monkeypatch):
    def boom(fh, **arrays):
        fh.write(b"half a file")
        raise KeyboardInterrupt

    monkeypatch.setattr(_download.np, "savez", boom)
    with pytest.raises(KeyboardInterrupt):
        fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA, quiet=True)
    assert _files(tmp_path / "2Dletters") == []


def test_download_if_missing_false_raises_without_a_request(server, tmp_path):
    with pytest.raises(FileNotFoundError, match=re.escape("lacks 1 of 1 letters (B)")):
        fetch_letters(data_home=tmp_path, base_url=server.url, checksums=SHA,
                      download_if_missing=False)
    assert server.requests == []


def test_base_url_and_data_home_from_the_environment(server, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(LETTERS_URL_ENV, server.url)
    monkeypatch.setenv(DATA_HOME_ENV, str(tmp_path / "home"))
    assert get_data_home() == tmp_path / "home"
    assert fetch_letters(checksums=SHA) == tmp_path / "home" / "2Dletters"
    assert len(server.requests) == 1


def test_get_data_home_defaults(tmp_path, monkeypatch):
    monkeypatch.delenv(DATA_HOME_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert get_data_home() == tmp_path / "pndmp"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert get_data_home() == get_data_home("~/.cache/pndmp")
    assert str(get_data_home()).endswith(os.path.join(".cache", "pndmp"))
    assert get_data_home(tmp_path / "x") == tmp_path / "x"


def test_pinned_table_and_url():
    assert sorted(LETTERS_SHA256) == [chr(c) for c in range(ord("A"), ord("Z") + 1)]
    assert all(re.fullmatch(r"[0-9a-f]{64}", v) for v in LETTERS_SHA256.values())
    assert LETTERS_BASE_URL == ("https://raw.githubusercontent.com/Tadinu/pbdlib-python/"
                                f"{LETTERS_COMMIT}/pbdlib/data/2Dletters/")


@pytest.fixture
def no_folder(tmp_path, monkeypatch):
    """No letters folder before the cache: no env var, no ../shared, a one-letter table."""
    monkeypatch.delenv(LETTERS_ENV, raising=False)
    monkeypatch.setattr(_letters, "_candidates", lambda: iter([tmp_path / "no_shared"]))
    monkeypatch.setattr(_download, "LETTERS_SHA256", SHA)


def test_letters_dir_falls_back_to_the_cache_and_downloads_once(server, tmp_path, no_folder,
                                                                monkeypatch, capsys):
    with pytest.raises(FileNotFoundError, match=re.escape(
            f"tried {tmp_path / 'no_shared'} and the cache {tmp_path / '2Dletters'} (lacks "
            f"B). Download them (3.2 MB, once) with `pndmp data letters`")):
        letters_dir(data_home=tmp_path, download_if_missing=False)
    monkeypatch.setenv(LETTERS_URL_ENV, server.url)
    demos = load_letters("B", data_home=tmp_path, n_demos=2)
    assert "[1/1] B.mat" in capsys.readouterr().err
    np.testing.assert_array_equal(demos[1][1], ARRAYS["pos"][1].T)
    assert letters_dir(data_home=tmp_path) == tmp_path / "2Dletters"
    assert letters_dir(data_home=tmp_path, download_if_missing=False) == tmp_path / "2Dletters"
    assert len(server.requests) == 1


def test_cli_data_letters(server, tmp_path, no_folder, run_cli):
    code, out, err = run_cli("data", "letters", "--data-home", tmp_path, "--url", server.url)
    assert code == 0, err
    assert out == f"2D letters: 1 files in {tmp_path / '2Dletters'}\n"
    assert "[1/1] B.mat" in err
    code, out, err = run_cli("-q", "data", "letters", "--data-home", tmp_path)
    assert (code, err) == (0, "") and len(server.requests) == 1
    assert run_cli("data")[0] == 2


def test_cli_data_letters_offline_is_one_error_line(closed_port_url, tmp_path, no_folder,
                                                    run_cli):
    code, out, err = run_cli("data", "letters", "--data-home", tmp_path, "--url",
                             closed_port_url, "--quiet")
    assert code == 1 and out == ""
    assert err.startswith(f"pndmp: error: could not download the 2D letters file "
                          f"{closed_port_url}B.mat: ")
    assert err.count("\n") == 1


def test_convert_rejects_other_files(tmp_path):
    buf = io.BytesIO()
    savemat(buf, {"x": np.zeros((2, 3))})
    with pytest.raises(ValueError, match=re.escape("must hold a variable 'demos', got ['x']")):
        convert_letter_mat(io.BytesIO(buf.getvalue()))
    with pytest.raises(ValueError, match="not a MATLAB file"):
        convert_letter_mat(io.BytesIO(b"not a mat file at all"))


def test_cli_if_missing_downloads_only_what_load_letters_cannot_find(server, tmp_path,
                                                                     no_folder, run_cli):
    code, out, err = run_cli("data", "letters", "--data-home", tmp_path, "--url", server.url,
                             "--if-missing", "--quiet")
    assert code == 0 and len(server.requests) == 1          # nothing found: downloaded
    code, out, err = run_cli("data", "letters", "--data-home", tmp_path, "--url", server.url,
                             "--if-missing")
    assert code == 0 and out == f"2D letters: found in {tmp_path / '2Dletters'}, nothing " \
                                "downloaded\n"
    assert len(server.requests) == 1                        # found: no request
