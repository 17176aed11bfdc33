"""One run per output folder, and no stored samples lost without being asked.

:func:`claim_output_folder` is the first thing a run does with its output folder:

1. It takes an exclusive ``fcntl`` lock on ``<out>/.missionseq.lock`` (the file holds the PID of
   the process that has it). A second run on the same folder gets :class:`FolderInUse` (exit code
   5) before it writes anything; the lock is released when the first run ends or dies (the kernel
   drops it with the process, even on SIGKILL).
2. If the folder holds an ``Analyze`` results store (``analysis.sqlite``) it is kept for
   ``resume``, deleted for ``overwrite``, and otherwise the run is refused with
   :class:`StoredSamples` (exit code 6) naming both options: a run never destroys stored samples
   it was not told to.
3. The previous run's ``run.json`` is removed, so the folder never shows the record of an older run
   while a new one runs (or after it was killed).
"""
from __future__ import annotations

import errno
import os
from pathlib import Path

from missionseq.lang.diagnostics import MissionseqError

__all__ = ["FolderInUse", "StoredSamples", "FolderClaim", "claim_output_folder", "LOCK_NAME", "STORE_NAME"]

LOCK_NAME = ".missionseq.lock"
STORE_NAME = "analysis.sqlite"


class FolderInUse(MissionseqError):
    """Another process is running into the same output folder: exit code 5."""

    exit_code = 5


class StoredSamples(MissionseqError):
    """The output folder holds stored ``Analyze`` samples and neither resume nor overwrite was asked: exit 6."""

    exit_code = 6


class FolderClaim:
    """The held lock of one output folder; :meth:`release` (or ``with``) gives it back."""

    def __init__(self, path: Path, fd: int) -> None:
        self.path = path
        self._fd: int | None = fd

    def release(self) -> None:
        if self._fd is not None:
            import fcntl

            try:
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            finally:
                os.close(self._fd)
                self._fd = None

    def __enter__(self) -> "FolderClaim":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _holder(lock: Path) -> str:
    try:
        text = lock.read_text(encoding="ascii", errors="replace").strip()
    except OSError:
        text = ""
    return text if text.isdigit() else "unknown"


def claim_output_folder(out_dir: Path | str, *, resume: bool = False, overwrite: bool = False) -> FolderClaim:
    """Lock ``out_dir`` for this process and make it ready for a new run (see the module notes).

    Raises
    ------
    FolderInUse
        If another process holds the folder's lock (nothing is written or removed).
    StoredSamples
        If the folder holds ``analysis.sqlite`` and neither ``resume`` nor ``overwrite`` is set
        (nothing is written or removed; the lock is released again).
    ValueError
        If both ``resume`` and ``overwrite`` are set.
    """
    import fcntl

    if resume and overwrite:
        raise ValueError("--resume and --overwrite contradict each other: give one")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lock = out / LOCK_NAME
    fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise FolderInUse(f"output folder {out}/ is in use by process {_holder(lock)}; wait for that "
                              "run to end or give another --out") from None
        raise
    claim = FolderClaim(out, fd)
    try:
        store = out / STORE_NAME
        if store.exists() and not resume:
            if not overwrite:
                raise StoredSamples(
                    f"output folder {out}/ holds stored Analyze samples ({STORE_NAME}); give --resume to "
                    "continue from them, --overwrite to discard them, or another --out")
            for suffix in ("", "-wal", "-shm", "-journal"):
                Path(str(store) + suffix).unlink(missing_ok=True)
        (out / "run.json").unlink(missing_ok=True)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
    except BaseException:
        claim.release()
        raise
    return claim
