"""The kernel caches of earlier source versions are deleted, and nothing else is."""

from vibrocapsule.core._jit import CORE_SOURCES_HASH, prune_stale_caches


def test_prune_deletes_only_cache_files_of_other_hashes(tmp_path):
    old, new = "0123456789abcdef", CORE_SOURCES_HASH
    stale = [f"exact.run_exact-412.py311-{old}.nbi", f"exact.run_exact-412.py311-{old}.1.nbc"]
    kept = [f"exact.run_exact-412.py311-{new}.nbi", f"exact.run_exact-412.py311-{new}.3.nbc",
            "exact.run_exact-412.py311.nbi",  # numba's own naming (no hash): not ours
            f"notes-{old}.txt", "exact.cpython-311.pyc"]
    for name in stale + kept:
        (tmp_path / name).write_bytes(b"x")
    assert prune_stale_caches(tmp_path, new) == len(stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept)
    assert prune_stale_caches(tmp_path / "missing", new) == 0
