"""A small terminal progress bar over samples: count, rate, ETA, failures.

A progress callback has the signature ``progress(done, total, failed)``; :class:`ProgressBar` is
one. Samples already in the store when a run resumes are counted in ``done`` from the first call
but not in the rate.
"""
from __future__ import annotations

import sys
import time
from typing import Protocol, TextIO


class ProgressCallback(Protocol):
    def __call__(self, done: int, total: int, failed: int) -> None: ...


def _clock(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class ProgressBar:
    """Draws ``label |#####.....| done/total  rate/s  ETA mm:ss  failed n`` on a stream.

    Parameters
    ----------
    label : str
        Text before the bar (e.g. ``"MC"``).
    stream : file, optional
        Where to draw (default ``sys.stderr``).
    enabled : bool, optional
        Force on or off; by default on only when ``stream`` is a TTY.
    quiet : bool
        Never draw (overrides ``enabled``).
    width : int
        Bar width in characters.
    min_interval : float
        Minimum seconds between redraws (the final state is always drawn).
    """

    def __init__(
        self,
        label: str = "",
        *,
        stream: TextIO | None = None,
        enabled: bool | None = None,
        quiet: bool = False,
        width: int = 30,
        min_interval: float = 0.1,
    ) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)()
        self.enabled = (not quiet) and (isatty if enabled is None else enabled)
        self.width = width
        self.min_interval = min_interval
        self._t0: float | None = None
        self._done0 = 0
        self._last_draw = -1e300
        self._finished = False

    def line(self, done: int, total: int, failed: int, now: float | None = None) -> str:
        """The text of the bar for a state (no drawing)."""
        now = time.perf_counter() if now is None else now
        if self._t0 is None:
            self._t0, self._done0 = now, done
        elapsed = now - self._t0
        new = done - self._done0
        rate = new / elapsed if elapsed > 0 and new > 0 else float("nan")
        eta = (total - done) / rate if rate == rate and rate > 0 else float("nan")
        frac = done / total if total else 1.0
        fill = int(round(self.width * frac))
        bar = "#" * fill + "." * (self.width - fill)
        rate_txt = f"{rate:7.2f}/s" if rate == rate else "     -/s"
        parts = [f"{self.label} |{bar}| {done}/{total}", rate_txt, f"ETA {_clock(eta)}"]
        if self._done0:
            parts.append(f"resumed {self._done0}")
        if failed:
            parts.append(f"failed {failed}")
        return "  ".join(parts).lstrip()

    def __call__(self, done: int, total: int, failed: int) -> None:
        now = time.perf_counter()
        text = self.line(done, total, failed, now)
        if not self.enabled or self._finished:
            return
        final = done >= total
        if final or now - self._last_draw >= self.min_interval:
            self._last_draw = now
            self.stream.write("\r" + text + ("\n" if final else ""))
            self.stream.flush()
            self._finished = final

    def close(self) -> None:
        """End the line if the bar was left unfinished (interrupted run)."""
        if self.enabled and not self._finished and self._t0 is not None:
            self.stream.write("\n")
            self.stream.flush()
            self._finished = True
