"""Keep numba's on-disk cache of the LWPPR kernels consistent with their sources.

Numba keys a cached function on the source file it is defined in (its path, size and
modification time). The LWPPR kernels call and inline each other across eleven modules
and read the layout constants of :mod:`~dmp_lwppr.lwppr._layout` as compile-time
globals, so after a change to one module (an editable install after ``git pull``, a
branch switch) a cached caller in an unchanged module keeps the old callee or the old
index of ``P``: a silently wrong kernel (``docs/decisions.md``, LWPPR 5zc: a multi-output
test failed on a stale cache after a merge). :func:`sync_cache` therefore drops every
cached kernel of the package when the digest of the kernel sources differs from the one
stamped beside the cache; numba then compiles afresh and writes the cache again.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from dmp_lwppr.recording._atomic import OutputError, write_bytes_atomic

#: The stamp file, beside numba's ``*.nbi`` / ``*.nbc`` files.
STAMP = "kernels.sha1"


def sources_digest(package: Path) -> str:
    """SHA-1 over the kernel sources of ``package`` (``_layout.py``, ``_kernels*.py``)."""
    h = hashlib.sha1()
    for p in sorted([package / "_layout.py", *package.glob("_kernels*.py")]):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def sync_cache(package: Path, cache: Path) -> bool:
    """Remove the cached kernels in ``cache`` if the sources of ``package`` changed.

    Parameters
    ----------
    package : Path
        The folder of the kernel modules.
    cache : Path
        Numba's cache folder for them (``package / "__pycache__"`` unless
        ``NUMBA_CACHE_DIR`` is set).

    Returns
    -------
    bool
        Whether stale files were removed. A folder that cannot be written (a read-only
        install) is left as it is: numba then does not cache there either.
    """
    digest = sources_digest(package)
    stamp = cache / STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    removed = False
    try:
        for p in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            p.unlink(missing_ok=True)
            removed = True
        cache.mkdir(exist_ok=True)
        write_bytes_atomic(stamp, digest.encode())
    except (OSError, OutputError):
        pass
    return removed


def sync_package_cache() -> None:
    """:func:`sync_cache` for this package, in numba's default cache location."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return  # a user-chosen cache folder mirrors the tree; left to the user
    here = Path(__file__).resolve().parent
    sync_cache(here, here / "__pycache__")
