"""The guard against numba caches that outlive a change in another kernel file (domains/_jit_cache.py)."""

from __future__ import annotations

from domains._jit_cache import drop_stale_cache, sources_digest


def _fake_cache(package):
    cache = package / "__pycache__"
    cache.mkdir(exist_ok=True)
    files = [cache / "dynamics.play_teams-125.py311.nbi", cache / "dynamics.play_teams-125.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"compiled")
    return files


def test_cache_files_go_when_any_source_of_the_package_changes(tmp_path):
    (tmp_path / "rover.py").write_text("x = 1\n")
    (tmp_path / "dynamics.py").write_text("y = 2\n")
    files = _fake_cache(tmp_path)
    assert drop_stale_cache(tmp_path)  # no digest recorded yet: the cache cannot be trusted
    assert not any(f.exists() for f in files)
    files = _fake_cache(tmp_path)
    assert not drop_stale_cache(tmp_path)  # same sources: the cache stays
    assert all(f.exists() for f in files)
    (tmp_path / "rover.py").write_text("x = 3\n")  # a callee changes, the caller's file does not
    assert drop_stale_cache(tmp_path)
    assert not any(f.exists() for f in files)
    assert (tmp_path / "__pycache__" / "kernel_sources.sha256").read_text().strip() == sources_digest(tmp_path)


def test_a_missing_cache_folder_is_created_with_the_digest(tmp_path):
    (tmp_path / "rover.py").write_text("x = 1\n")
    assert not drop_stale_cache(tmp_path)  # nothing to drop
    assert (tmp_path / "__pycache__" / "kernel_sources.sha256").read_text().strip() == sources_digest(tmp_path)


def test_a_change_in_a_subpackage_drops_the_caches_of_every_folder(tmp_path):
    """The rover's kernels live in a subpackage and compile in kernels of the parent (domains.fastexp):
    one digest covers the tree, and every folder's cache goes with it."""
    (tmp_path / "fastexp.py").write_text("x = 1\n")
    sub = tmp_path / "rover"
    sub.mkdir()
    (sub / "teams.py").write_text("y = 2\n")
    top, inner = _fake_cache(tmp_path), _fake_cache(sub)
    assert drop_stale_cache(tmp_path)
    top, inner = _fake_cache(tmp_path), _fake_cache(sub)
    assert not drop_stale_cache(tmp_path)
    (sub / "teams.py").write_text("y = 3\n")
    assert drop_stale_cache(tmp_path)
    assert not any(f.exists() for f in top + inner)
