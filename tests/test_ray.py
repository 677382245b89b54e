"""The Ray backends: the serial backend's numbers, a checked address, a stated wait for a cluster, and no Ray
process left behind when the driver is killed.

The process tests start real ``python -m cceea.run`` / ``python -m cceea.sweep`` processes.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from cceea import train
from tests.configs import TINY
from tests.test_ccea import SMALL, progress_without_seconds

ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize("learner", ["ga", "pgpe"])
def test_ray_backend_matches_serial(tmp_path, learner):
    over = [f"learner.name={learner}"]
    serial = train(SMALL, overrides=over, out=tmp_path / "serial", progress=False)
    on_ray = train(SMALL, overrides=[*over, "parallel.backend=ray", "parallel.workers=2"], out=tmp_path / "ray",
                   progress=False)
    assert not ray.is_initialized()  # the local Ray the run started is shut down with it
    assert progress_without_seconds(on_ray.out) == progress_without_seconds(serial.out)


def cli(argv: list[str], env: dict[str, str] | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """``python -m ARGV`` from this checkout, with ``env`` added to the environment (RAY_ADDRESS unset)."""
    full = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"} | {"PYTHONPATH": str(ROOT)} | (env or {})
    return subprocess.run([sys.executable, "-m", *argv], cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          env=full)


def tiny_config(tmp_path: Path, **fields) -> Path:
    path = tmp_path / "c.yaml"
    path.write_text(json.dumps({**TINY, **fields}))
    return path


FORMS = "expected auto, local, HOST:PORT or ray://HOST:PORT (e.g. 10.0.0.5:6379)"


@pytest.mark.parametrize("address", ["nonsense", "localhost:abc", "127.0.0.1:99999", "ray://", "host:port:1"])
def test_a_malformed_address_is_one_line_before_anything_is_written(tmp_path, address):
    run = cli(["cceea.run", str(tiny_config(tmp_path)), "--out", str(tmp_path / "r"), "--quiet",
               "--set", "parallel.backend=ray", "--set", f"parallel.address={address}"])
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        f"error: parallel.address {address!r}: not a Ray address; {FORMS}"], run.stderr
    assert not (tmp_path / "r").exists()


def test_a_malformed_ray_address_variable_is_one_line(tmp_path):
    run = cli(["cceea.run", str(tiny_config(tmp_path)), "--out", str(tmp_path / "r"), "--quiet",
               "--set", "parallel.backend=ray"], env={"RAY_ADDRESS": "no-port"})
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        f"error: RAY_ADDRESS 'no-port': not a Ray address; {FORMS}"], run.stderr


def test_a_malformed_sweep_address_is_one_line(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"name": "t", "base": str(tiny_config(tmp_path)), "seeds": 1,
                                     "grid": {"reward.selector": ["uniform", "dmcs"]}}))
    run = cli(["cceea.sweep", str(sweep), "--out", str(tmp_path / "s"), "--backend", "ray", "--address", "nonsense"])
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and lines[-1] == f"error: --address 'nonsense': not a Ray address; {FORMS}", run.stderr
    assert "Traceback" not in run.stderr


def test_an_unreachable_cluster_is_waited_for_with_a_stated_limit(tmp_path):
    started = time.monotonic()
    # port 1 of this machine refuses at once: the wait is the stated limit, not Ray's minutes of retries
    run = cli(["cceea.run", str(tiny_config(tmp_path)), "--out", str(tmp_path / "r"), "--quiet",
               "--set", "parallel.backend=ray", "--set", "parallel.address=127.0.0.1:1"],
              env={"CCEEA_RAY_TIMEOUT": "2"})
    took = time.monotonic() - started
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and len(lines) == 2, run.stderr
    assert lines[0] == ("note: waiting for the Ray cluster at 127.0.0.1:1 (Connection refused); giving up after 2 s "
                        "(CCEEA_RAY_TIMEOUT sets it)")
    assert lines[1] == ("error: no Ray cluster answered at 127.0.0.1:1 within 2 s (Connection refused); start one "
                        "(ray start --head) or fix the address; CCEEA_RAY_TIMEOUT sets the wait")
    assert took < 100  # (Ray alone retried for over two minutes)


@pytest.mark.parametrize("value", ["abc", "0", "-3", "inf"])
def test_a_bad_wait_limit_is_one_line(tmp_path, value):
    run = cli(["cceea.run", str(tiny_config(tmp_path)), "--out", str(tmp_path / "r"), "--quiet",
               "--set", "parallel.backend=ray"], env={"CCEEA_RAY_TIMEOUT": value})
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        f"error: CCEEA_RAY_TIMEOUT {value!r}: expected a number of seconds above 0"], run.stderr


@pytest.mark.slow
def test_a_killed_driver_leaves_no_ray_process_of_its_own(tmp_path):
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "r"
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"} | {"PYTHONPATH": str(ROOT)}
    driver = subprocess.Popen([sys.executable, "-m", "cceea.run", str(tiny_config(tmp_path, generations=100000)),
                               "--out", str(out), "--quiet", "--set", "parallel.backend=ray",
                               "--set", "parallel.workers=2"], cwd=ROOT, env=env, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 240
        names: set[str] = set()
        # training has begun and Ray's agents are up (they start a little after the raylet)
        while not ((out / "seed_0" / "progress.csv").exists() and {"DashboardAgent", "RuntimeEnvAgent"} <= names):
            assert driver.poll() is None and time.monotonic() < deadline, driver.stderr.read()
            time.sleep(0.5)
            ray_procs = psutil.Process(driver.pid).children(recursive=True)
            names = {n for p in ray_procs for n in ("DashboardAgent", "RuntimeEnvAgent") if n in _name(p)}
        ray_procs = psutil.Process(driver.pid).children(recursive=True)
    finally:
        driver.send_signal(signal.SIGKILL)
        driver.wait()
    deadline = time.monotonic() + 5  # Ray alone leaves its agents for ten seconds and more
    while time.monotonic() < deadline and [p for p in ray_procs if _alive(p)]:
        time.sleep(0.2)
    left = [(p.pid, _name(p)) for p in ray_procs if _alive(p)]
    for p in ray_procs:  # never leave them to the next test, whatever the assert says
        if _alive(p):
            p.kill()
    assert not left, left


def _name(p) -> str:
    try:
        return " ".join(p.cmdline()) or p.name()
    except Exception:
        return ""


def _alive(p) -> bool:
    import psutil

    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False
