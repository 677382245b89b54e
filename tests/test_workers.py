"""Worker faults with real processes: a killed parent, a killed worker, shutdown, a process-group Ctrl-C.

The checks are of events (every worker exits, the crash is reported before the other workers finish), with
generous deadlines only so that a failure cannot hang the suite; how fast shutdown is belongs to the
benchmark, not here.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from cceea.loop.workers import Evaluator, WorkerCrashed

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork and /proc are Linux-specific")


def _gone(pid: int) -> bool:
    """Whether ``pid`` has exited (a zombie waiting for a reaper counts as exited)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")


# How long a test waits for an event before it calls it lost (a liveness deadline, not a speed target).
DEADLINE_S = 30.0


def _wait_gone(pids: list[int], timeout: float = DEADLINE_S) -> None:
    """Return once every pid has exited; AssertionError naming the survivors after ``timeout``."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if all(_gone(p) for p in pids):
            return
        time.sleep(0.01)
    alive = [p for p in pids if not _gone(p)]
    for p in alive:  # do not leave them behind for the rest of the suite
        os.kill(p, signal.SIGKILL)
    raise AssertionError(f"workers {alive} still alive {timeout} s after their parent's death")


def _signal_and_wait(proc: subprocess.Popen, how: int, workers: list[int]) -> None:
    """Send ``how`` to the parent ``proc``, wait for it, then for its ``workers`` to exit."""
    proc.send_signal(how)
    proc.wait(timeout=DEADLINE_S)
    _wait_gone(workers)


def _workers_once_training(proc: subprocess.Popen, out: Path) -> list[int]:
    """The worker pids of a ``python -m cceea.run --out out`` run, once its progress.csv has 3 generations."""
    progress = out / "seed_0" / "progress.csv"
    deadline = time.time() + 120
    while time.time() < deadline and not (progress.exists() and len(progress.read_text().splitlines()) > 3):
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    return [int(p) for p in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()]


def _reap(proc: subprocess.Popen) -> None:
    """Kill and wait for ``proc`` if a failed test left it running."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()


# A parent that starts 3 workers, prints their pids, and then either idles or keeps them busy.
_PARENT = textwrap.dedent("""
    import sys, time
    from cceea.loop.workers import Evaluator

    def busy(x):
        time.sleep(60)
        return x

    ev = Evaluator("multiprocess", 4)
    ev.start()
    print(" ".join(str(p.pid) for p in ev._processes.procs), flush=True)
    if sys.argv[1] == "busy":
        ev.map(busy, [0, 1, 2, 3])
    else:
        time.sleep(60)
""")


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
@pytest.mark.parametrize("activity", ["idle", "busy"])
def test_workers_exit_when_their_parent_dies(how, activity):
    proc = subprocess.Popen([sys.executable, "-c", _PARENT, activity], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 3
        time.sleep(0.3)  # let the busy workers start their task
        assert not any(_gone(p) for p in pids)
        _signal_and_wait(proc, how, pids)
    finally:
        _reap(proc)


def test_workers_of_a_killed_run_exit(tmp_path):
    """``python -m cceea.run CFG --workers 2`` SIGKILLed while it trains: its workers exit too."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cceea.run", str(ROOT / "runs" / "quick.yaml"), "--out", str(out),
                             "--quiet", "--workers", "3", "--set", "generations=100000"], cwd=ROOT,
                            stderr=subprocess.PIPE, text=True)
    try:
        children = _workers_once_training(proc, out)
        assert len(children) == 2
        _signal_and_wait(proc, signal.SIGKILL, children)
    finally:
        _reap(proc)


def _square(x):
    return x * x


@pytest.mark.parametrize("workers", [2, 9])
def test_shutdown_leaves_no_worker_for_any_worker_count(workers):
    ev = Evaluator("multiprocess", workers)
    assert ev.map(_square, list(range(workers))) == [x * x for x in range(workers)]
    pids = [p.pid for p in ev._processes.procs]
    ev.close()  # joins the workers (killing any that linger), so none is left when it returns
    assert all(_gone(p) for p in pids)


def _sleep_then_mark(task):
    seconds, marker = task
    time.sleep(seconds)
    if marker:
        Path(marker).touch()
    return seconds


def test_a_dead_worker_is_noticed_before_the_others_finish(tmp_path):
    with Evaluator("multiprocess", 9) as ev:
        ev.start()
        victim = ev._processes.procs[-1]
        # Every worker sleeps, then marks its task done; the last one is killed while they sleep.
        killer = subprocess.Popen([sys.executable, "-c", f"import os, time; time.sleep(0.5); os.kill({victim.pid}, 9)"])
        tasks = [(0.0, "")] + [(DEADLINE_S, str(tmp_path / f"done_{i}")) for i in range(8)]
        with pytest.raises(WorkerCrashed, match=r"worker died \(killed by SIGKILL\)"):
            ev.map(_sleep_then_mark, tasks)
        assert not list(tmp_path.glob("done_*"))  # reported while the other workers were still busy
        killer.wait()


@pytest.mark.parametrize("victim", [0, 2, 5])
def test_a_killed_worker_gives_worker_died_not_a_broken_pipe(victim):
    """SIGKILL of one of 6 workers, then a generation's big tasks are written: always WorkerCrashed."""
    big = np.zeros(200_000)  # 1.6 MB: more than a pipe's buffer, so writing to a dead worker fails
    with Evaluator("multiprocess", 7) as ev:
        ev.map(_square, [1] * 7)
        proc = ev._processes.procs[victim]
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(timeout=5)
        with pytest.raises(WorkerCrashed, match="worker died"):
            ev.map(_square, [big] * 7)


@pytest.mark.parametrize(("every", "said"), [(100000, "holds no checkpoint yet"), (1, "checkpoints kept in")])
def test_process_group_ctrl_c_stops_quietly(tmp_path, every, said):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cceea.run", str(ROOT / "runs" / "quick.yaml"), "--out", str(out),
                             "--quiet", "--workers", "3", "--set", "generations=100000",
                             "--set", f"checkpoint_every={every}"], cwd=ROOT,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        children = _workers_once_training(proc, out)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=DEADLINE_S)
        assert proc.returncode == 130
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
        # One line naming the folder and whether there is a checkpoint to resume from.
        assert len(err.strip().splitlines()) == 1 and said in err and str(out) in err, err
        _wait_gone(children)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


# ------------------------------------------------------------------ workers that keep their populations


def _small_cfg(ccea=None, **ga):
    from cceea import resolve_config

    return resolve_config({"generations": 100, "domain": {"rovers": 6, "pois": 6, "types": 2, "coupling": 2,
                                                          "world_size": 20, "steps": 10},
                           "learner": {"ga": {"pop_size": 8, **ga}}, "ccea": ccea or {},
                           "reward": {"shaping": "dpp", "selector": "uniform"},
                           "evaluation": {"eval_every": 3, "test_worlds": 2}})


def _rows(run):
    return [{k: v for k, v in row.items() if k != "seconds"} for row in run.history]


@pytest.mark.parametrize(("ccea", "ga"), [({}, {}), ({"teams_per_individual": 3}, {"n_elites": 0})])
def test_workers_that_keep_populations_match_serial_and_receive_only_indices(monkeypatch, ccea, ga):
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import ForkWorkers

    sent = []
    submit = ForkWorkers.submit_chunks

    def spy(self, tasks):
        sent.append([("parents" if t.share.parents is not None else "survivors") for t in tasks])
        return submit(self, tasks)

    monkeypatch.setattr(ForkWorkers, "submit_chunks", spy)
    cfg = _small_cfg(ccea, **ga)
    serial, pooled = Coevolution(cfg, 4), Coevolution(cfg, 4)
    pooled.warm_up()
    with Evaluator("serial") as ev1, Evaluator("multiprocess", 3) as ev3:
        for g in range(6):
            serial.step(ev1)
            pooled.step(ev3)
            if g == 3:  # populations replaced from outside (as a benchmark or a user may): parents are resent
                serial.learner.populations = serial.learner.populations[:, ::-1].copy()
                pooled.learner.populations = pooled.learner.populations[:, ::-1].copy()
    assert _rows(serial) == _rows(pooled)
    np.testing.assert_array_equal(serial.learner.populations, pooled.learner.populations)
    assert sent == [["parents"] * 2] + [["survivors"] * 2] * 3 + [["parents"] * 2] + [["survivors"] * 2]


def test_two_runs_sharing_workers_stay_identical_to_serial():
    from cceea.loop.coevolution import Coevolution

    cfg = _small_cfg()
    a, b, ref_a, ref_b = (Coevolution(cfg, s) for s in (1, 2, 1, 2))
    a.warm_up()
    with Evaluator("serial") as ev1, Evaluator("multiprocess", 2) as ev2:
        for _ in range(4):
            for run in (a, b):
                run.step(ev2)
            for run in (ref_a, ref_b):
                run.step(ev1)
    assert _rows(a) == _rows(ref_a) and _rows(b) == _rows(ref_b)
