"""Ctrl-C inside numba's conversion of a ``np.random.Generator`` (cceea.loop.interrupts): a KeyboardInterrupt, not a
SIGSEGV.

numba 0.65 converts a Generator argument with calls to ``ctypes.cast`` (Python code, where a pending SIGINT's
handler runs) and reads the result without a NULL check, so a Ctrl-C landing there killed the process with
SIGSEGV. Each test runs the interrupted process in a subprocess and looks at how it ended. The ``stress``
tests (``pytest -m stress``) send thousands of SIGINTs, and Ctrl-C real runs at random moments under load.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals and /proc are POSIX/Linux")

# How long a test waits for a child before it calls it hung (a liveness deadline, not a speed target).
DEADLINE_S = 120.0


def _ended(proc: subprocess.CompletedProcess) -> str:
    """How a child ended, for an assertion message."""
    how = f"killed by {signal.Signals(-proc.returncode).name}" if proc.returncode < 0 else f"exit {proc.returncode}"
    return f"{how}; stdout {proc.stdout[-2000:]!r}; stderr {proc.stderr[-2000:]!r}"


def _sigint_as_at_a_terminal() -> None:
    """In a child, before Python starts: SIGINT at its default, so that Python raises KeyboardInterrupt on it, as
    at a terminal. (A job started in the background of a non-interactive shell inherits SIGINT ignored, and
    Python then installs no handler.)"""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _python(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-X", "faulthandler", "-c", code, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=DEADLINE_S, preexec_fn=_sigint_as_at_a_terminal)


# SIGINT arrives while numba converts the Generator: ctypes.cast is where numba runs Python code, so a cast
# that signals its own process reproduces, every time, a Ctrl-C landing at the worst moment.
_CTRL_C_IN_CONVERSION = textwrap.dedent("""
    import ctypes, os, signal, sys
    import numpy as np
    from cceea.loop.operators import mutate, mutation_draws

    rng = np.random.default_rng(0)
    call = {"mutate": lambda: mutate(np.zeros((2, 3, 4)), rng, 0.5, 0.5),
            "mutation_draws": lambda: mutation_draws(24, rng, 0.5, 0.5)}[sys.argv[1]]
    call()  # compiled (or loaded) before the signal is armed
    real_cast = ctypes.cast

    def cast(obj, typ):
        ctypes.cast = real_cast
        os.kill(os.getpid(), signal.SIGINT)  # delivered before kill returns: the handler runs in this function
        return real_cast(obj, typ)

    ctypes.cast = cast
    try:
        call()
    except KeyboardInterrupt:
        print("KeyboardInterrupt", ctypes.cast is real_cast)
""")


@pytest.mark.parametrize("operator", ["mutate", "mutation_draws"])
def test_ctrl_c_while_numba_converts_the_generator_raises_keyboard_interrupt(operator):
    proc = _python(_CTRL_C_IN_CONVERSION, operator)
    assert proc.returncode == 0 and proc.stdout.split() == ["KeyboardInterrupt", "True"], _ended(proc)


def test_sigint_deferred_leaves_the_handler_as_it_was_and_raises_once():
    from cceea.loop.interrupts import sigint_deferred

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # Python's own, as at a terminal
    try:
        before = signal.getsignal(signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            with sigint_deferred():
                os.kill(os.getpid(), signal.SIGINT)
                os.kill(os.getpid(), signal.SIGINT)  # a second Ctrl-C in the block: still one KeyboardInterrupt
                assert signal.getsignal(signal.SIGINT) is not before
        assert signal.getsignal(signal.SIGINT) is before
        with sigint_deferred():  # nothing sent, nothing raised
            pass
        assert signal.getsignal(signal.SIGINT) is before
    finally:
        signal.signal(signal.SIGINT, previous)


def test_sigint_deferred_is_a_no_op_when_sigint_has_no_python_handler():
    from cceea.loop.interrupts import sigint_deferred

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as in an evaluation worker
    try:
        with sigint_deferred():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, previous)


# ------------------------------------------------------------------------------------------------ stress


# A storm of SIGINTs at random moments while the GA's operators run: a SIGALRM timer fires every 10-200 us and
# its handler sends SIGINT, one at a time (re-armed only inside the try, so the harness itself never lets one
# escape). Once it has caught argv[1] interrupts it prints how many, and how many were held back by
# cceea.loop.interrupts (raised from there: they landed inside a jitted call).
_STORM = textwrap.dedent("""
    import json, os, random, signal, sys
    import numpy as np
    from cceea.loop.operators import mutate, mutation_draws

    wanted = int(sys.argv[1])
    rng, delays = np.random.default_rng(0), random.Random(0)
    genomes = np.zeros((6, 10, 40))
    mutate(genomes, rng, 0.1, 0.1), mutation_draws(genomes.size, rng, 0.1, 0.1)
    state = {"armed": False, "caught": 0, "deferred": 0}

    def on_alarm(signum, frame):
        signal.setitimer(signal.ITIMER_REAL, delays.uniform(1e-5, 2e-4))
        if state["armed"]:
            state["armed"] = False
            os.kill(os.getpid(), signal.SIGINT)

    signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, 1e-4)
    while state["caught"] < wanted:
        try:
            state["armed"] = True
            while True:
                mutate(genomes, rng, 0.1, 0.1)
                mutation_draws(genomes.size, rng, 0.1, 0.1)
        except KeyboardInterrupt as exc:
            state["caught"] += 1
            tb = exc.__traceback__
            while tb.tb_next is not None:
                tb = tb.tb_next
            state["deferred"] += tb.tb_frame.f_code.co_filename.endswith("interrupts.py")
    signal.setitimer(signal.ITIMER_REAL, 0)
    print(json.dumps(state))
""")


@pytest.mark.stress
def test_a_storm_of_sigints_in_the_ga_operators_never_crashes():
    wanted = 20_000
    proc = _python(_STORM, str(wanted))
    assert proc.returncode == 0, _ended(proc)
    state = json.loads(proc.stdout)
    # Some of them landed inside the jitted calls (where they crashed the process before) and were held back.
    assert state["caught"] == wanted and state["deferred"] > 0, state


def _ctrl_c_a_run(out: Path, every: int, delay: float) -> tuple[int, str]:
    """Start ``python -m cceea.run runs/quick.yaml --workers 3`` in its own process group, Ctrl-C the group
    ``delay`` seconds after its third generation; its exit status and stderr."""
    proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "cceea.run", str(ROOT / "runs" / "quick.yaml"),
                             "--out", str(out), "--quiet", "--workers", "3", "--set", "generations=100000",
                             "--set", f"checkpoint_every={every}"], cwd=ROOT, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_sigint_as_at_a_terminal)
    try:
        progress = out / "seed_0" / "progress.csv"
        deadline = time.monotonic() + DEADLINE_S
        while not (progress.exists() and len(progress.read_text().splitlines()) > 3):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.02)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGINT)
        err = proc.communicate(timeout=DEADLINE_S)[1]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err


@pytest.mark.stress
def test_runs_ctrl_c_at_random_moments_under_load_stop_quietly(tmp_path):
    """A run Ctrl-C'd at a random moment of training while a SIGINT storm
    (:func:`test_a_storm_of_sigints_in_the_ga_operators_never_crashes`'s child) loads the machine."""
    load = subprocess.Popen([sys.executable, "-c", _STORM, str(10**9)], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_as_at_a_terminal)
    rng = random.Random(0)
    failures = []
    try:
        for i in range(16):
            code, err = _ctrl_c_a_run(tmp_path / f"run{i}", every=(100000, 1)[i % 2], delay=rng.uniform(0.0, 1.0))
            if code != 130 or len(err.strip().splitlines()) != 1 or "Traceback" in err:
                failures.append(f"run {i}: exit {code}: {err[-1500:]}")
        assert load.poll() is None, f"the load's storm ended: {load.returncode} {load.stderr.read()[-2000:]}"
    finally:
        load.kill()
        load.wait()
    assert not failures, "\n".join(failures)
