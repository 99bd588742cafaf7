"""rrarm.analysis.parallel_save: every job done once it returns, on forked children or in the
parent; a child that fails leaves its jobs to the parent; an error in the parent is raised."""
from __future__ import annotations

import os

import pytest

from rrarm.analysis.parallel_save import save_in_parallel


def writer(folder):
    def save(job):
        (folder / f"{job}.txt").write_text(f"{job} by {os.getpid()}")
    return save


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_every_job_is_written(tmp_path, workers):
    save_in_parallel(list(range(7)), writer(tmp_path), workers)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.txt" for k in range(7))
    writers = {p.read_text().split(" by ")[1] for p in tmp_path.iterdir()}
    assert len(writers) == min(workers, 7)                # the shares went to that many processes


def test_a_failing_child_leaves_its_jobs_to_the_parent(tmp_path):
    parent = os.getpid()
    save = writer(tmp_path)

    def fragile(job):
        if os.getpid() != parent:
            raise RuntimeError("a child cannot write")
        save(job)

    save_in_parallel(list(range(6)), fragile, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.txt" for k in range(6))
    assert {p.read_text().split(" by ")[1] for p in tmp_path.iterdir()} == {str(parent)}


def test_an_error_in_the_parent_is_raised_after_the_children_finish(tmp_path):
    parent = os.getpid()

    def save(job):
        if os.getpid() == parent:
            raise OSError("disk full")
        (tmp_path / f"{job}.txt").write_text("ok")

    with pytest.raises(OSError, match="disk full"):
        save_in_parallel(list(range(4)), save, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["1.txt", "3.txt"]   # the child's share, complete


def test_when_fork_fails_the_parent_writes_everything(tmp_path, monkeypatch):
    def no_fork():
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    save_in_parallel(list(range(5)), writer(tmp_path), 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.txt" for k in range(5))
