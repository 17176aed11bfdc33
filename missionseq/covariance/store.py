"""The results store: every finished sample committed to an SQLite file as it arrives.

One file (for example ``<output folder>/samples.sqlite``) holds any number of *runs* (``"UT"``,
``"LC"``, ``"MC"``, ``"study/MC"`` ...). A run has a fingerprint of everything that determines its
samples (method, parameters, input mean and covariance, the black box's identity); resuming a run
whose fingerprint differs is refused with both configurations shown. Samples are stored with their
float64 values as raw bytes, so a resumed run reads back exactly what was computed.

Durability: WAL journal, ``synchronous=NORMAL``, one transaction per finished sample or chunk. A
killed process loses nothing committed; after a power cut the database is intact and at most the
last few commits are missing (those samples are recomputed on resume, with identical values).
"""
from __future__ import annotations

import hashlib
import json
import sqlite3
import time
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from missionseq.covariance.samples import SampleRecord
from missionseq.covariance.validation import CovarianceError

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema_info (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY,
    fingerprint TEXT NOT NULL,
    meta TEXT NOT NULL,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS samples (
    run_id TEXT NOT NULL REFERENCES runs(run_id),
    idx INTEGER NOT NULL,
    input BLOB NOT NULL,
    outputs BLOB,
    success INTEGER NOT NULL,
    status TEXT NOT NULL,
    iterations INTEGER,
    wall_s REAL NOT NULL,
    finished REAL NOT NULL,
    PRIMARY KEY (run_id, idx)
);
"""


class StoreError(CovarianceError):
    """The results store cannot be used as asked (different run, existing samples, bad file)."""


def make_fingerprint(config: Mapping[str, Any], arrays: Mapping[str, NDArray[np.float64]] | None = None) -> str:
    """SHA-256 of a JSON-serialisable ``config`` and the exact bytes of some arrays."""
    h = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for key in sorted(arrays or {}):
        a = np.ascontiguousarray(np.asarray(arrays[key], dtype=float))
        h.update(key.encode() + str(a.shape).encode() + a.tobytes())
    return h.hexdigest()


def _blob(a: NDArray[np.float64] | None) -> bytes | None:
    return None if a is None else np.ascontiguousarray(a, dtype="<f8").tobytes()


def _array(b: bytes | None) -> NDArray[np.float64] | None:
    return None if b is None else np.frombuffer(b, dtype="<f8").astype(float)


class StoredRun:
    """One run inside a :class:`ResultsStore` (made by :meth:`ResultsStore.open_run`)."""

    def __init__(self, store: "ResultsStore", run_id: str, fingerprint: str, meta: Mapping[str, Any]) -> None:
        self.store = store
        self.run_id = run_id
        self.fingerprint = fingerprint
        self.meta = dict(meta)

    def completed_indices(self) -> set[int]:
        """Indices of the samples already stored (successful or failed)."""
        cur = self.store.connection.execute("SELECT idx FROM samples WHERE run_id = ?", (self.run_id,))
        return {int(r[0]) for r in cur}

    def record(self, rec: SampleRecord) -> None:
        """Commit one sample."""
        self.record_many([rec])

    def record_many(self, recs: Iterable[SampleRecord]) -> None:
        """Commit several samples in one transaction. A repeated index raises :class:`StoreError`."""
        now = time.time()
        rows = [
            (self.run_id, int(r.index), _blob(r.input), _blob(r.outputs), int(r.success), r.status,
             r.iterations, float(r.wall_s), now)
            for r in recs
        ]
        con = self.store.connection
        try:
            with con:
                con.executemany("INSERT INTO samples VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
        except sqlite3.IntegrityError as exc:
            raise StoreError(f"run {self.run_id!r}: a sample index was recorded twice ({exc})") from exc

    def load_all(self) -> list[SampleRecord]:
        """Every stored sample, sorted by index."""
        cur = self.store.connection.execute(
            "SELECT idx, input, outputs, success, status, iterations, wall_s FROM samples "
            "WHERE run_id = ? ORDER BY idx",
            (self.run_id,),
        )
        return [
            SampleRecord(int(i), _array(x), _array(y), bool(s), str(st), None if it is None else int(it), float(w))
            for i, x, y, s, st, it, w in cur
        ]

    def __len__(self) -> int:
        cur = self.store.connection.execute("SELECT COUNT(*) FROM samples WHERE run_id = ?", (self.run_id,))
        return int(cur.fetchone()[0])


class ResultsStore:
    """An SQLite results file (created if missing).

    Parameters
    ----------
    path : str or Path
        The database file, e.g. ``out/samples.sqlite``.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.connection = sqlite3.connect(str(self.path), timeout=30.0)
            self.connection.execute("PRAGMA journal_mode=WAL")
            self.connection.execute("PRAGMA synchronous=NORMAL")
            with self.connection:
                self.connection.executescript(_SCHEMA)
                row = self.connection.execute("SELECT version FROM schema_info").fetchone()
                if row is None:
                    self.connection.execute("INSERT INTO schema_info VALUES (?)", (SCHEMA_VERSION,))
                elif int(row[0]) != SCHEMA_VERSION:
                    raise StoreError(f"{self.path}: results store schema {row[0]}, expected {SCHEMA_VERSION}")
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a usable results store ({exc})") from exc

    def run_ids(self) -> list[str]:
        """Names of the runs in the file."""
        return [r[0] for r in self.connection.execute("SELECT run_id FROM runs ORDER BY created")]

    def open_run(
        self, run_id: str, fingerprint: str, meta: Mapping[str, Any] | None = None, *, mode: str = "new"
    ) -> StoredRun:
        """Open (or create) a run.

        Parameters
        ----------
        run_id : str
            Name of the run within the file.
        fingerprint : str
            Identity of the run's configuration (:func:`make_fingerprint`).
        meta : mapping, optional
            Human-readable configuration (JSON-serialisable), shown when fingerprints differ.
        mode : {"new", "resume", "overwrite"}
            ``"new"`` refuses a run that already has samples; ``"resume"`` continues it (refusing a
            different fingerprint) or starts it if absent; ``"overwrite"`` deletes its samples.
        """
        if mode not in ("new", "resume", "overwrite"):
            raise StoreError(f"open_run: unknown mode {mode!r}")
        meta = dict(meta or {})
        con = self.connection
        row = con.execute("SELECT fingerprint, meta FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        with con:
            if row is not None and mode == "overwrite":
                con.execute("DELETE FROM samples WHERE run_id = ?", (run_id,))
                con.execute("DELETE FROM runs WHERE run_id = ?", (run_id,))
                row = None
            if row is None:
                con.execute(
                    "INSERT INTO runs VALUES (?, ?, ?, ?)",
                    (run_id, fingerprint, json.dumps(meta, sort_keys=True, default=str), time.time()),
                )
                return StoredRun(self, run_id, fingerprint, meta)
        stored_fp, stored_meta_text = row
        stored_meta = json.loads(stored_meta_text)
        run = StoredRun(self, run_id, stored_fp, stored_meta)
        n = len(run)
        if stored_fp != fingerprint:
            keys = sorted(set(stored_meta) | set(meta))
            diff = [f"{k}: stored {stored_meta.get(k)!r}, now {meta.get(k)!r}"
                    for k in keys if json.dumps(stored_meta.get(k), default=str) != json.dumps(meta.get(k), default=str)]
            raise StoreError(
                f"{self.path}: run {run_id!r} ({n} samples) was made with a different configuration; "
                f"refusing to mix them. " + ("; ".join(diff) if diff else "(inputs or black box differ)")
                + ". Use another output folder or overwrite it."
            )
        if mode == "new" and n > 0:
            raise StoreError(
                f"{self.path}: run {run_id!r} already has {n} samples; resume it or overwrite it"
            )
        return run

    def close(self) -> None:
        self.connection.close()

    def __enter__(self) -> "ResultsStore":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
