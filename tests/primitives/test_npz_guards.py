"""The npz reader checks sizes and dtypes from the zip headers before loading any array."""

from __future__ import annotations

import io
import json
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from mpgrammar.limits import LimitError
from primitives.errors import PrimitiveError
from primitives.library import PrimitiveLibrary

SHIPPED = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data" / "library.npz"


def _arrays() -> dict[str, np.ndarray]:
    with np.load(SHIPPED, allow_pickle=False) as data:
        return {key: np.array(data[key]) for key in data.files}


def _write(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    with open(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return path


def test_the_shipped_library_passes_the_guards():
    assert len(PrimitiveLibrary.load(SHIPPED)) == 7


def test_a_zip_bomb_is_refused_from_its_headers(tmp_path, monkeypatch):
    arrays = _arrays()
    arrays["state_std_floor"] = np.zeros(40_000_000 // 8)  # 40 MB of zeros, 40 kB deflated
    path = _write(tmp_path / "bomb.npz", arrays)
    assert path.stat().st_size < 1_000_000
    monkeypatch.setenv("MPGRAMMAR_MAX_ARRAY_BYTES", str(10 << 20))
    tracemalloc.start()
    with pytest.raises(LimitError, match=r"bomb.npz: npz arrays of \d+ bytes uncompressed"):
        PrimitiveLibrary.load(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 5 << 20  # refused without inflating it


def test_an_array_header_declaring_more_than_its_member_is_refused(tmp_path):
    path = tmp_path / "liar.npz"
    with zipfile.ZipFile(path, "w") as archive:
        header = io.BytesIO()
        np.lib.format.write_array(header, _arrays()["header"])
        archive.writestr("header.npy", header.getvalue())
        liar = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            liar, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
        )
        archive.writestr("state_std_floor.npy", liar.getvalue() + bytes(64))
    with pytest.raises(PrimitiveError, match="'state_std_floor' declares 8000000000000 bytes"):
        PrimitiveLibrary.load(path)


@pytest.mark.parametrize(
    ("key", "value", "error", "message"),
    [
        (
            "0/weight_mean",
            lambda: np.array(["x"] * 3),
            PrimitiveError,
            r"'0/weight_mean' holds <U1",
        ),
        ("header", lambda: np.array(3.0), PrimitiveError, r"'header' holds float64 values"),
        (
            "header",
            lambda: np.array(_header(follow_prob="abc")),
            PrimitiveError,
            r"malformed library entry \(could not convert string to float: 'abc'\)",
        ),
        ("header", lambda: np.array("[" * 50 + "]" * 50), LimitError, "MAX_JSON_DEPTH"),
        ("header", lambda: np.array('{"format": NaN}'), PrimitiveError, "NaN is not a JSON"),
    ],
)
def test_wrong_dtypes_and_header_values_are_named(tmp_path, key, value, error, message):
    arrays = _arrays()
    arrays[key] = value()
    with pytest.raises(error, match=message):
        PrimitiveLibrary.load(_write(tmp_path / "bad.npz", arrays))


def _header(**changes: object) -> str:
    header = json.loads(str(_arrays()["header"]))
    header.update(changes)
    return json.dumps(header)


def test_a_member_that_is_not_an_array_is_refused(tmp_path):
    path = tmp_path / "odd.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(PrimitiveError, match=r"member 'readme.txt'"):
        PrimitiveLibrary.load(path)
