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


def near_ties(count: int) -> np.ndarray:
    """Decimals of 11 significant digits ending in 5 (halfway between two 10-digit texts before
    binary rounding), at every magnitude, and powers of ten with their neighbours: where scaling
    to ten digits in floating point can round the other way than printf's exact conversion."""
    rng = np.random.default_rng(7)
    mantissa = rng.integers(10**9, 10**10, size=count) * 10 + 5
    ties = mantissa * 10.0 ** rng.integers(-300, 290, size=count)
    powers = 10.0 ** np.arange(-307, 308)
    edges = np.concatenate([powers, np.nextafter(powers, 0), np.nextafter(powers, np.inf),
                            9.9999999995 * powers, 9.99999999949 * powers])
    return np.concatenate([ties, -ties, edges])


def test_near_ties_and_powers_of_ten_are_printfs():
    data = near_ties(50_000)
    assert module.csv_text(data.reshape(-1, 1)) == savetxt(data.reshape(-1, 1))


def test_near_ties_defeat_rounding_in_double():
    # The test above could not fail if these values were easy: ten digits from a double scaling
    # (what a fast formatter without the exact fallback would do) disagree with printf on some.
    data = np.abs(near_ties(50_000))
    data = data[data > 1e-298]                               # 10^(9 - exponent) stays finite
    exponent = np.floor(np.log10(data))
    naive = np.round(data * 10.0 ** (9 - exponent))
    exact = np.array([float(f"{v:.9e}".split("e")[0].replace(".", "")) for v in data])
    assert np.count_nonzero(naive != exact) > 100
