"""numba's on-disk cache for the kernels, keyed on the source of every kernel file.

A ``@njit(cache=True)`` function's cached machine code contains every compiled function it calls
(``inline="always"`` helpers and ordinary calls alike), and numba inlines module-level constants.
numba's index key is only the function's *own* file, so a kernel whose helper lives in another
file (``rhs_core`` calling ``harmonic_accel``, ``moon_rotation`` calling ``cheb_posvel``) kept
its stale code after that helper was edited - twice giving false results.

:class:`KernelSourcesLocator` is registered first among numba's cache locators for functions
defined in this package: its source stamp is the SHA-256 of all ``*.py`` files of
``missionseq/kernels`` (names and contents), so editing any of them invalidates every kernel's
cache. The kernels call nothing compiled outside this folder (``tests/kernels/test_kernel_cache.py``
checks the invalidation on a copy of the package). Cache files go where numba would put them:
``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` next to the source, else the user-wide cache.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba.core import caching, config

KERNELS_DIR = Path(__file__).resolve().parent


_DIGESTS: dict[tuple, str] = {}


def kernel_sources_digest(folder: Path = KERNELS_DIR) -> str:
    """SHA-256 (hex) of the names and contents of the ``*.py`` files in ``folder`` (re-read
    whenever a file's size or modification time changes)."""
    files = sorted(folder.glob("*.py"))
    key = (str(folder),) + tuple((p.name, st.st_mtime_ns, st.st_size) for p in files for st in (p.stat(),))
    digest = _DIGESTS.get(key)
    if digest is None:
        h = hashlib.sha256()
        for p in files:
            h.update(p.name.encode() + b"\0")
            h.update(p.read_bytes())
            h.update(b"\0")
        digest = _DIGESTS[key] = h.hexdigest()
    return digest


class KernelSourcesLocator(caching._CacheLocator):
    """Cache locator of the functions in ``missionseq/kernels``: the stamp covers all kernel sources."""

    def __init__(self, py_func, py_file: str, cache_path: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = cache_path

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self):
        # computed when a dispatcher is created (each kernel module's import), so an edit made
        # between two runs is always seen
        return ("missionseq.kernels", kernel_sources_digest(Path(self._py_file).resolve().parent))

    def get_disambiguator(self) -> str:
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            path = Path(py_file).resolve()
        except (OSError, TypeError):
            return None
        if path.parent != KERNELS_DIR or not path.exists():
            return None
        candidates = []
        if config.CACHE_DIR:
            candidates.append(os.path.join(config.CACHE_DIR, cls.get_suitable_cache_subpath(str(path))))
        else:
            candidates.append(str(path.parent / "__pycache__"))
            from numba.misc.appdirs import AppDirs

            user = AppDirs(appname="numba", appauthor=False).user_cache_dir
            candidates.append(os.path.join(user, cls.get_suitable_cache_subpath(str(path))))
        for cache_path in candidates:
            self = cls(py_func, str(path), cache_path)
            try:
                self.ensure_cache_path()
            except OSError:
                continue
            return self
        return None


def install() -> None:
    """Put :class:`KernelSourcesLocator` first in numba's locator list (idempotent)."""
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    if KernelSourcesLocator not in impl._locator_classes:
        impl._locator_classes.insert(0, KernelSourcesLocator)
