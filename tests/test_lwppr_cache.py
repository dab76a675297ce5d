"""The numba cache of the LWPPR kernels follows their sources (``lwppr._cache``)."""

from __future__ import annotations

from pathlib import Path

from dmp_lwppr.lwppr import _cache


def _package(tmp_path: Path) -> tuple[Path, Path]:
    pkg = tmp_path / "lwppr"
    pkg.mkdir()
    (pkg / "_layout.py").write_text("P_A = 0\n")
    (pkg / "_kernels_a.py").write_text("def f(): return 1\n")
    (pkg / "regressor.py").write_text("x = 1\n")  # not a kernel source
    cache = pkg / "__pycache__"
    cache.mkdir()
    return pkg, cache


def _cached(cache: Path) -> list[str]:
    for name in ("_kernels_a.f-1.py311.nbi", "_kernels_a.f-1.py311.1.nbc"):
        (cache / name).write_bytes(b"compiled")
    return sorted(p.name for p in cache.iterdir() if p.suffix in (".nbi", ".nbc"))


def test_cached_kernels_are_dropped_when_a_kernel_source_changes(tmp_path):
    pkg, cache = _package(tmp_path)
    _cached(cache)
    assert _cache.sync_cache(pkg, cache)  # no stamp yet: whatever is cached is unknown
    assert not list(cache.glob("*.nb?"))
    assert (cache / _cache.STAMP).read_text() == _cache.sources_digest(pkg)
    names = _cached(cache)
    assert not _cache.sync_cache(pkg, cache)  # same sources: the cache stays
    assert sorted(p.name for p in cache.glob("*.nb?")) == names
    (pkg / "regressor.py").write_text("x = 2\n")  # not a kernel: the cache stays
    assert not _cache.sync_cache(pkg, cache)
    (pkg / "_layout.py").write_text("P_A = 1\n")  # a layout index moved
    assert _cache.sync_cache(pkg, cache)
    assert not list(cache.glob("*.nb?"))
    _cached(cache)
    (pkg / "_kernels_b.py").write_text("def g(): return 2\n")  # a new kernel module
    assert _cache.sync_cache(pkg, cache)


def test_a_cache_folder_that_cannot_be_written_is_left_alone(tmp_path):
    pkg, cache = _package(tmp_path)
    (cache / _cache.STAMP).mkdir()  # the stamp cannot be read nor replaced
    assert _cache.sync_cache(pkg, cache) is False


def test_the_package_cache_carries_the_digest_of_the_installed_sources():
    import dmp_lwppr.lwppr._layout  # noqa: F401  (runs the sync at import)

    here = Path(_cache.__file__).resolve().parent
    stamp = here / "__pycache__" / _cache.STAMP
    if stamp.exists():  # absent only where the folder is read-only
        assert stamp.read_text() == _cache.sources_digest(here)
