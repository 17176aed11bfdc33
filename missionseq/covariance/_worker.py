"""Worker bootstrap for parallel execution (process pool and Dask workers).

This is the one place in the package with module-level mutable state, on purpose: a worker
process keeps the unpickled black box between tasks, keyed by the SHA-256 of its pickled bytes, so
that its ``setup()`` (numba compilation, script loading, ...) runs once per worker process rather
than once per task or per sample. The cache holds at most a few functions (least recently used are
dropped). The parent process never uses this module's cache: serial runs call ``f`` directly.
"""
from __future__ import annotations

import gc
import hashlib
import pickle
import threading
from collections import OrderedDict
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from missionseq.covariance.samples import SampleRecord, evaluate_sample

_MAX_CACHED = 4
_cache: "OrderedDict[str, Callable[[NDArray[np.float64]], Any]]" = OrderedDict()
_lock = threading.Lock()


def token_of(payload: bytes) -> str:
    """Cache key of a pickled function."""
    return hashlib.sha256(payload).hexdigest()


def call_setup(f: object) -> None:
    """Run ``f.setup()`` if ``f`` defines one."""
    setup = getattr(f, "setup", None)
    if callable(setup):
        setup()


def cached_function(token: str, payload: bytes) -> Callable[[NDArray[np.float64]], Any]:
    """The unpickled, set-up function for ``token`` in this process (unpickled on first use)."""
    with _lock:
        f = _cache.get(token)
        if f is None:
            f = pickle.loads(payload)
            call_setup(f)
            # a worker lives for its samples: what the set-up loaded stays out of the cyclic
            # collector's full passes (see missionseq.interp.run.frozen_heap)
            gc.collect()
            gc.freeze()
            _cache[token] = f
            while len(_cache) > _MAX_CACHED:
                _cache.popitem(last=False)
        else:
            _cache.move_to_end(token)
        return f


def run_chunk(token: str, payload: bytes, indices: list[int], inputs: NDArray[np.float64]) -> list[SampleRecord]:
    """Evaluate one chunk of samples in a worker process."""
    f = cached_function(token, payload)
    return [evaluate_sample(f, int(i), inputs[k]) for k, i in enumerate(indices)]
