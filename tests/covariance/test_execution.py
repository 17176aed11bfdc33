"""Executors, the results store and resume after SIGKILL."""
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from missionseq.covariance import (
    Execution,
    ExecutionError,
    ResultsStore,
    StoreError,
    monte_carlo,
    run_samples,
    unscented_transform,
)
from missionseq.covariance.toys import BusyPlanner

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import _resume_child as child  # noqa: E402


def same_stats(a, b):
    for name in ("mean", "cov", "sigma", "inputs"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert a.failed == b.failed and a.calls == b.calls
    for key in ("sigma", "delta"):
        for ci in ("ci95", "ci95_bootstrap"):
            assert getattr(a, ci)[key].lo.tobytes() == getattr(b, ci)[key].lo.tobytes()
            assert getattr(a, ci)[key].hi.tobytes() == getattr(b, ci)[key].hi.tobytes()


def test_chunking_and_order_do_not_change_samples():
    f = BusyPlanner(iterations=50, fail_above=1.0)
    X = np.random.default_rng(3).normal(size=(40, 6))
    ref = run_samples(f, X)
    for chunk in (1, 3, 17, 64):
        recs = run_samples(f, X, chunk_size=chunk)
        assert all(a.same_values(b) for a, b in zip(ref, recs))
    # evaluating in reverse order, one at a time, gives the same per-index values
    rev = {i: run_samples(f, X[i : i + 1])[0] for i in reversed(range(40))}
    assert all(ref[i].outputs.tobytes() == rev[i].outputs.tobytes() for i in range(40))
    assert sum(not r.success for r in ref) == int((X[:, 0] > 1.0).sum()) > 0


def test_serial_process_and_dask_are_bitwise_identical(tmp_path):
    log = tmp_path / "setups.txt"
    f = BusyPlanner(iterations=200, fail_above=1.5, setup_log=str(log))
    mean, cov = child.MEAN, child.COV
    serial = monte_carlo(f, mean, cov, samples=120, seed=7)
    log.unlink()
    proc = monte_carlo(f, mean, cov, samples=120, seed=7, execution=Execution("process", workers=2, chunk_size=3))
    pids = log.read_text().split()
    assert len(pids) == len(set(pids)) <= 2  # setup once per worker process, not per task (40 tasks)
    log.unlink()
    dask = monte_carlo(f, mean, cov, samples=120, seed=7, execution=Execution("dask", workers=2, dask_address="local", chunk_size=3))
    pids = log.read_text().split()
    assert len(pids) == len(set(pids)) <= 2
    same_stats(serial, proc)
    same_stats(serial, dask)
    assert serial.failed > 0
    assert all(a.same_values(b) for a, b in zip(serial.records, dask.records))


def test_unpicklable_function_is_a_clear_error():
    with pytest.raises(ExecutionError, match="top-level"):
        run_samples(lambda x: x, np.zeros((3, 2)), executor="process", workers=2)


def test_store_refuses_other_runs_and_existing_samples(tmp_path):
    path = tmp_path / "s.sqlite"
    f = BusyPlanner(iterations=10)
    a = child.run(str(path), 20, resume=False)
    with pytest.raises(StoreError, match="already has 20 samples"):
        child.run(str(path), 20, resume=False)
    with pytest.raises(StoreError, match="different configuration"):
        monte_carlo(f, child.MEAN, child.COV, samples=20, seed=2024, execution=Execution(store=ResultsStore(path), resume=True))
    with pytest.raises(StoreError, match="different configuration.*seed"):
        monte_carlo(child.PLANNER, child.MEAN, child.COV, samples=20, seed=1,
                    execution=Execution(store=ResultsStore(path), resume=True))
    # the same run resumed: nothing recomputed; extended: only the new samples computed
    calls = []
    b = child.run(str(path), 20, resume=True, progress=lambda d, t, fl: calls.append(d))
    assert calls == [20]
    same_stats(a, b)
    calls.clear()
    c = child.run(str(path), 30, resume=True, progress=lambda d, t, fl: calls.append(d))
    assert calls[0] == 20 and calls[-1] == 30
    same_stats(c, child.run(None, 30, resume=False))
    # UT and MC share a file under different run names
    st = ResultsStore(path)
    unscented_transform(f, child.MEAN, child.COV, execution=Execution(store=st))
    assert set(st.run_ids()) == {"MC", "UT"}


def _count(path):
    try:
        con = sqlite3.connect(str(path), timeout=5)
        n = con.execute("SELECT COUNT(*) FROM samples").fetchone()[0]
        con.close()
        return n
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("executor,workers", [("serial", 1), pytest.param("process", 2, marks=pytest.mark.slow)])
def test_resume_after_sigkill_is_bitwise_identical(tmp_path, executor, workers):
    path = tmp_path / "mc.sqlite"
    n = 500
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "_resume_child.py"), str(path), str(n), executor, str(workers)],
        start_new_session=True,  # the package is imported from the checkout, also by the child:
        env={**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(HERE.parents[1]),
                                                                       os.environ.get("PYTHONPATH")]))},
    )
    try:
        deadline = time.time() + 60
        while _count(path) < 150 and time.time() < deadline and proc.poll() is None:
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the child and its pool workers
    finally:
        proc.wait()
    killed_at = _count(path)
    assert 150 <= killed_at < n, f"child stored {killed_at} samples before the kill"
    progress = []
    resumed = child.run(str(path), n, resume=True, progress=lambda d, t, f: progress.append(d))
    assert progress[0] == killed_at  # committed samples were not recomputed
    con = sqlite3.connect(str(path))
    idx = [r[0] for r in con.execute("SELECT idx FROM samples ORDER BY idx")]
    con.close()
    assert idx == list(range(n))  # none lost, none repeated
    fresh = child.run(None, n, resume=False)
    same_stats(resumed, fresh)
    assert all(a.same_values(b) for a, b in zip(resumed.records, fresh.records))
