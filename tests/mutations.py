"""The mutations of the property tests of files rrarm reads (tests/scenarios/test_mutation_property.py,
tests/sweep/test_sweep_mutation_property.py): every path into a file's data, and one change at one
of them."""
from __future__ import annotations


def paths_of(value, prefix=()):
    """Every path (tuple of keys / indices) to a value inside the nested data."""
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from paths_of(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from paths_of(v, (*prefix, i))


KINDS = ["replace", "replace", "replace", "delete", "unknown_key", "duplicate_text"]


def mutate(data, path, kind, new):
    """data with the value at path replaced by new, deleted, or given an unknown key holding new
    (kind 'duplicate_text' is the caller's: a key given twice exists only as text)."""
    if not path:
        return new if kind == "replace" else data
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    last = path[-1]
    if kind == "replace":
        parent[last] = new
    elif kind == "delete":
        del parent[last]
    elif kind == "unknown_key" and isinstance(parent[last], dict):
        parent[last]["no_such_field"] = new
    return data
