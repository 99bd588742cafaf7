"""Python's cyclic garbage collector in a short command: rrarm-sim's process lives a second or two,
allocates a few hundred thousand objects while it imports and builds (pydantic schemas, CasADi
graphs, the controllers' registry), and frees its large arrays by reference counting, not by the
collector.  With CPython's default thresholds (700, 10, 10) the collector ran about 120 times in
`rrarm-sim scenarios/mrac.yaml --no-figures`, one of them over every object, and once more over
all of them at exit: about 0.1 s of CPU (bench/command.py measures the command).

few_collections(): a first-generation threshold of 100 000 new objects for the command's
duration (the earlier thresholds restored after), so a collection comes only with a real pile of
garbage.  frozen_at_exit(): the surviving objects moved to the permanent generation before the
interpreter exits (gc.freeze), so its final collection does not traverse them again; only for a
process that is about to exit (the console entry points), never for a caller of main().  It is
called inside few_collections(), before the default thresholds are restored: some 80 000 objects
are in the first generation by then, far over its default threshold of 700, and the first
allocation after the restore collected them all (0.03-0.09 s, measured in
`rrarm-sim scenarios/mrac.yaml --no-figures`); gc.freeze empties the generations first."""
from __future__ import annotations

import gc
from contextlib import contextmanager

COMMAND_THRESHOLD = (100_000, 50, 1000)


@contextmanager
def few_collections():
    old = gc.get_threshold()
    gc.set_threshold(*COMMAND_THRESHOLD)
    try:
        yield
    finally:
        gc.set_threshold(*old)


def frozen_at_exit(code: int) -> int:
    """The exit code, after every surviving object is frozen (the process exits next)."""
    gc.freeze()
    return code
