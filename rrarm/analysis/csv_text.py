"""timeseries.csv's numbers as text, fast: a run of the paper's 400 s at output_dt = 0.01 s is
40 001 rows of some 30 columns, and np.savetxt formats them one Python %-operation per row (about
1 s, most of a `rrarm-sim --no-figures` run).  The same "%.10g" text comes from a small C function
(csv_text.c: the ten digits from a long double scaling, printf itself only where that could round
differently), compiled once into the cache (rrarm.model.ccompile, checksummed) and called through
ctypes on blocks of rows in parallel threads; without a compiler, np.savetxt writes the same bytes."""
from __future__ import annotations

import ctypes
import hashlib
import os
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path

import numpy as np

from rrarm.model.ccompile import CompilerError, cached_library

SOURCE = Path(__file__).with_name("csv_text.c")
MIN_BLOCK = 5000   # rows per thread at least (a thread costs ~0.1 ms)
CELL = 24          # the longest "%.10g" of a double: "-1.234567891e-308" is 17 characters, plus a separator


@lru_cache(maxsize=1)
def _function():
    """The compiled rrarm_csv_text, or None when it cannot be built."""
    text = SOURCE.read_bytes()
    digest = hashlib.sha256(text).hexdigest()
    try:
        lib = cached_library("csv_text", digest[:16], "rrarm_csv_text.so", digest, sources=[SOURCE])
    except CompilerError:
        return None
    library = ctypes.CDLL(str(lib))
    library.rrarm_csv_init.restype = None
    library.rrarm_csv_init()                  # the table of powers of ten, before any thread uses it
    fn = library.rrarm_csv_text
    fn.restype = ctypes.c_long
    fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_long]
    return fn


def _formatted(fn, block: np.ndarray) -> memoryview | None:
    rows, cols = block.shape
    capacity = rows * cols * CELL + 1
    out = np.empty(capacity, np.uint8)                          # not zero-filled: only `used` bytes are read
    used = fn(block.ctypes.data, rows, cols, out.ctypes.data, capacity)   # ctypes releases the GIL meanwhile
    return memoryview(out)[:used] if used >= 0 else None


def _texts(data: np.ndarray) -> list:
    """The CSV lines of data as a list of byte blocks, formatted in C on all cores, or np.savetxt's
    text in one block when the C function is not at hand."""
    data = np.ascontiguousarray(data, dtype=float)
    fn = _function()
    if fn is not None:
        parts = max(1, min(os.cpu_count() or 1, len(data) // MIN_BLOCK))
        blocks = np.array_split(data, parts)
        if parts == 1:
            texts = [_formatted(fn, blocks[0])]
        else:
            with ThreadPoolExecutor(parts) as pool:
                texts = list(pool.map(lambda b: _formatted(fn, np.ascontiguousarray(b)), blocks))
        if all(t is not None for t in texts):
            return texts
    from io import BytesIO
    buffer = BytesIO()
    np.savetxt(buffer, data, fmt="%.10g", delimiter=",")
    return [buffer.getvalue()]


def csv_text(data: np.ndarray) -> bytes:
    """The rows of data (2-D) as CSV lines, each value "%.10g" (np.savetxt's text)."""
    return b"".join(_texts(data))


def write_csv(path: Path, header: list[str], data: np.ndarray) -> None:
    """header line, then csv_text(data), in one file (the blocks written as formatted, not joined)."""
    with open(path, "wb") as f:
        f.write((",".join(header) + "\n").encode())
        for text in _texts(data):
            f.write(text)
