"""timeseries.csv's text (rrarm.analysis.csv_text) is byte for byte what np.savetxt(fmt="%.10g")
writes: every magnitude, subnormals, signed zeros, NaN with either sign bit, infinities; row counts
that split into several blocks or none; and the fallback without a compiler."""
from __future__ import annotations

import io

import numpy as np
import pytest

from rrarm.analysis import csv_text as module


def savetxt(data) -> bytes:
    out = io.BytesIO()
    np.savetxt(out, data, fmt="%.10g", delimiter=",")
    return out.getvalue()


def awkward(rows: int, cols: int) -> np.ndarray:
    rng = np.random.default_rng(rows)
    data = rng.normal(size=(rows, cols)) * 10.0 ** rng.integers(-320, 308, size=(rows, cols))
    special = [np.nan, -np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, 1.7976931348623157e308, 0.1, 1e10, 123456789012.0]
    data.flat[: len(special)] = special[: data.size]
    return data


@pytest.mark.parametrize("rows, cols", [(0, 3), (1, 1), (7, 11), (12_001, 5), (30_003, 4)])
def test_the_text_is_savetxts(rows, cols):
    data = awkward(rows, cols)
    assert module.csv_text(data) == savetxt(data)


def test_without_a_compiler_savetxt_writes_it(monkeypatch):
    monkeypatch.setattr(module, "_function", lambda: None)
    data = awkward(100, 4)
    assert module.csv_text(data) == savetxt(data)


def test_the_compiled_function_is_used():
    assert module._function() is not None            # this machine has a C compiler (the suite needs one)


def test_write_csv_puts_the_header_first(tmp_path):
    data = awkward(3, 2)
    module.write_csv(tmp_path / "t.csv", ["t", "q1"], data)
    assert (tmp_path / "t.csv").read_bytes() == b"t,q1\n" + savetxt(data)
