"""missionseq: a GMAT-style scripted mission-sequence engine.

The public entry point is :func:`load`, which parses and checks a script and
returns a :class:`~missionseq.api.Mission` whose ``run`` method executes it.
"""
from __future__ import annotations

import os as _os

# The engine's linear algebra is on small matrices (6x6 STMs, Jacobians of a few hundred
# columns), where a threaded BLAS only spins: measured on a loaded 2-core machine, one SVD of a
# 102x166 Jacobian took 1.6 s with OpenBLAS's default threads and 7 ms with one. One BLAS thread
# unless the user chose otherwise (effective when numpy is imported after missionseq, as by the
# command line and worker processes; missionseq.interp.run also limits the pool at run time).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"

__all__ = ["__version__", "load"]


def load(path, **kwargs):
    """Parse and check a mission script; see :func:`missionseq.api.load`."""
    from missionseq.api import load as _load

    return _load(path, **kwargs)
