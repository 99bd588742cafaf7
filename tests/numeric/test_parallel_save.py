"""rrarm.analysis.parallel_save: every job done once it returns, exactly once, on forked children or
in the parent (which job where is up to how fast each process is); a child that fails leaves its
jobs to the parent; an error in the parent is raised after the children finish; the parent can do
other work before it joins in."""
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
    assert 1 <= len(writers) <= min(workers, 7)           # at most that many processes wrote


def test_each_job_is_done_once(tmp_path):
    log = tmp_path / "log"

    def save(job):
        with open(log, "a") as f:                         # O_APPEND: lines from several processes stay whole
            f.write(f"{job}\n")
    save_in_parallel(list(range(40)), save, 3)
    assert sorted(int(x) for x in log.read_text().split()) == list(range(40))


def test_the_parent_works_before_it_joins_in(tmp_path):
    from rrarm.analysis.parallel_save import in_parallel
    save = writer(tmp_path)
    with in_parallel(list(range(5)), save, 2) as work:
        (tmp_path / "other.txt").write_text("the parent's own work")
        work()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*(f"{k}.txt" for k in range(5)), "other.txt"])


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
    go_r, go_w = os.pipe()                    # the child's first job waits for the parent's first
    waited = []

    def save(job):
        if os.getpid() == parent:
            os.write(go_w, b"x")
            raise OSError("disk full")
        if not waited:
            waited.append(os.read(go_r, 1))
        (tmp_path / f"{job}.txt").write_text("ok")

    with pytest.raises(OSError, match="disk full"):
        save_in_parallel(list(range(4)), save, 2)
    os.close(go_r)
    os.close(go_w)
    # the parent failed on the one job it took; the child, still running, did all the others
    assert len(list(tmp_path.iterdir())) == 3


def test_an_error_in_the_block_is_raised_after_the_children_finish(tmp_path):
    from rrarm.analysis.parallel_save import in_parallel
    with pytest.raises(RuntimeError, match="metrics"):
        with in_parallel(list(range(4)), writer(tmp_path), 2):
            raise RuntimeError("metrics failed")
    assert len(list(tmp_path.iterdir())) == 4           # the child took every job meanwhile


def test_when_fork_fails_the_parent_writes_everything(tmp_path, monkeypatch):
    def no_fork():
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    save_in_parallel(list(range(5)), writer(tmp_path), 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.txt" for k in range(5))
