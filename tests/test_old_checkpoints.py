"""Checkpoints written by earlier versions resume bit-identically: every learner's state in the format of
cceea 80431ba (tests/data/old_checkpoints/README.md), resumed to a later generation, gives exactly the
progress rows of the uninterrupted run."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cceea import train

OLD = Path(__file__).resolve().parent / "data" / "old_checkpoints"
CASES = ("ga", "snes", "pgpe", "openai_es", "cma", "pg_reinforce", "pg_ppo")


def _without_seconds(path: Path) -> list[str]:
    return [line.rsplit(",", 1)[0] for line in path.read_text().splitlines()]


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("case", CASES)
def test_an_old_checkpoint_resumes_to_the_uninterrupted_run(tmp_path, case, workers):
    """The uninterrupted run was serial; the resumed one is serial, or has a forked worker besides this process."""
    folder = tmp_path / case
    shutil.copytree(OLD / case, folder, ignore=shutil.ignore_patterns("uninterrupted_progress.csv"))
    backend = "serial" if workers == 1 else "multiprocess"
    resumed = train(resume=folder, overrides=["generations=10", f"parallel.backend={backend}",
                                              f"parallel.workers={workers}"], progress=False)
    assert _without_seconds(resumed.out / "seed_0" / "progress.csv") == \
        _without_seconds(OLD / case / "uninterrupted_progress.csv")
