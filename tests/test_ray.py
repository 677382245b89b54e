"""The Ray backend gives the serial backend's numbers."""

from __future__ import annotations

import pytest

from cceea import train
from tests.test_ccea import SMALL, progress_without_seconds

ray = pytest.importorskip("ray")


@pytest.mark.slow
def test_ray_backend_matches_serial(tmp_path):
    serial = train(SMALL, out=tmp_path / "serial", progress=False)
    on_ray = train(SMALL, overrides=["parallel.backend=ray", "parallel.workers=2"], out=tmp_path / "ray",
                   progress=False)
    assert not ray.is_initialized()  # the local Ray the run started is shut down with it
    assert progress_without_seconds(on_ray.out) == progress_without_seconds(serial.out)
