"""missionseq.kernels

The compiled (numba) kernels. Their on-disk cache is keyed on the source of every file in this
folder (:mod:`missionseq.kernels._cache`), installed here before any kernel is defined.
"""
from missionseq.kernels._cache import install as _install_cache

_install_cache()
