"""A terminal progress bar for long propagations and sample loops.

One line, redrawn in place with ``\\r``::

    Propagate |##########..........|  50.0%  43200/86400 s  1.2e+04 s/s  ETA 00:04  failed 2

It works for a known total (a propagation: seconds of the time span) and for counts (samples,
iterations), and for an unknown total (``total=None``: no bar, no ETA). Redraws are throttled to
at most ``1 / min_interval`` per second (10 Hz by default); the final state is always drawn.
Nothing is drawn unless enabled: by default only when the stream is a TTY and not ``quiet``.
"""
from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

__all__ = ["ProgressBar", "format_duration"]


def format_duration(seconds: float) -> str:
    """``mm:ss`` or ``h:mm:ss``; ``--:--`` when unknown (NaN or infinite)."""
    if not math.isfinite(seconds) or seconds < 0:
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def _num(x: float) -> str:
    """A compact number: integers as such, others with 4 significant digits."""
    if float(x).is_integer() and abs(x) < 1e9:
        return str(int(x))
    return f"{x:.4g}"


class ProgressBar:
    """Draw progress towards ``total`` on a text stream.

    Parameters
    ----------
    total : float or None
        The value at completion (seconds of a time span, a sample count); ``None`` if unknown.
    label : str
        Text before the bar, e.g. ``'Propagate'`` or ``'MonteCarlo'``.
    unit : str
        Unit of the values (``'s'``, ``'samples'``); shown after the numbers and in the rate.
    enabled : bool, optional
        Force drawing on or off; default: on when ``stream.isatty()`` and not ``quiet``.
    stream : text stream, optional
        Where to draw (default ``sys.stderr``).
    quiet : bool
        Never draw (``--quiet``); overrides ``enabled``.
    width : int
        Bar width in characters.
    min_interval : float
        Minimum seconds between redraws.
    clock : callable
        Monotonic clock in seconds (injectable for tests).

    Notes
    -----
    The rate counts only progress made since the first update, so a resumed loop that starts
    at ``value > 0`` does not report an inflated rate. Extra fields (``failed=2``) given to
    :meth:`set` or :meth:`update` are shown after the ETA when non-zero.
    """

    def __init__(self, total: float | None, *, label: str = "", unit: str = "",
                 enabled: bool | None = None, stream: TextIO | None = None,
                 quiet: bool = False, width: int = 24, min_interval: float = 0.1,
                 clock: Callable[[], float] = time.monotonic, delay: float = 0.0) -> None:
        if total is not None and not total > 0:
            raise ValueError(f"progress total must be positive or None, got {total}")
        self.total = None if total is None else float(total)
        self.label = label
        self.unit = unit
        self.stream: TextIO = stream if stream is not None else sys.stderr
        isatty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = (not quiet) and (isatty if enabled is None else bool(enabled))
        self.width = int(width)
        self.min_interval = float(min_interval)
        self._clock = clock
        self.value = 0.0
        self.extras: dict[str, float] = {}
        self._t0: float | None = None
        self._v0 = 0.0
        self._last_draw = -math.inf
        self._last_len = 0
        self._drawn_value = math.nan
        #: nothing is drawn until this many seconds after the first update, so short tasks stay silent
        self.delay = float(delay)
        self._drawn = False
        self._closed = False
        self.draws = 0

    # ------------------------------------------------------------------ state
    def update(self, n: float = 1, **extras: float) -> None:
        """Advance by ``n`` (and set any extra fields)."""
        self.set(self.value + n, **extras)

    def set(self, value: float, **extras: float) -> None:
        """Set the progress to ``value`` (and any extra fields, e.g. ``failed=3``)."""
        now = self._clock()
        if self._t0 is None:
            self._t0, self._v0 = now, float(value)
        self.value = float(value)
        self.extras.update(extras)
        done = self.total is not None and self.value >= self.total
        if now - self._t0 < self.delay:
            return
        if (done and self.value != self._drawn_value) or now - self._last_draw >= self.min_interval:
            self._draw(now)

    def callback(self) -> Callable[[int, int, int], None]:
        """A ``progress(done, total, failed)`` function driving this bar (the callback shape
        of the covariance sample loops); ``total`` replaces the bar's total when it changes."""
        def progress(done: int, total: int, failed: int) -> None:
            if total and total > 0:
                self.total = float(total)
            self.set(done, failed=failed)
        return progress

    # ------------------------------------------------------------------ text
    def rate(self, now: float | None = None) -> float:
        """Progress per second since the first update (NaN before any progress)."""
        now = self._clock() if now is None else now
        if self._t0 is None:
            return math.nan
        elapsed = now - self._t0
        gained = self.value - self._v0
        return gained / elapsed if elapsed > 0 and gained > 0 else math.nan

    def text(self, now: float | None = None) -> str:
        """The line as it would be drawn now (no ``\\r``)."""
        now = self._clock() if now is None else now
        rate = self.rate(now)
        unit = f" {self.unit}" if self.unit else ""
        parts = [self.label] if self.label else []
        if self.total is not None:
            frac = min(max(self.value / self.total, 0.0), 1.0)
            fill = int(self.width * frac)
            bar = "|" + "#" * fill + "." * (self.width - fill) + "|"
            parts = [f"{self.label} {bar}" if self.label else bar]
            parts.append(f"{100 * frac:.1f}%")
            parts.append(f"{_num(self.value)}/{_num(self.total)}{unit}")
        else:
            parts.append(f"{_num(self.value)}{unit}")
        per = f"{self.unit}/s" if self.unit else "/s"
        parts.append(f"{rate:.3g} {per}" if math.isfinite(rate) else f"- {per}")
        if self.total is not None:
            eta = (self.total - self.value) / rate if math.isfinite(rate) else math.nan
            parts.append(f"ETA {format_duration(max(eta, 0.0) if math.isfinite(eta) else eta)}")
        else:
            parts.append(f"elapsed {format_duration(now - (self._t0 or now))}")
        parts += [f"{k} {_num(v)}" for k, v in self.extras.items() if v]
        return "  ".join(parts)

    def _draw(self, now: float) -> None:
        if not self.enabled or self._closed:
            return
        line = self.text(now)
        pad = " " * max(0, self._last_len - len(line))   # blank what a longer line left
        self.stream.write("\r" + line + pad)
        self.stream.flush()
        self._last_len = len(line)
        self._last_draw = now
        self._drawn = True
        self._drawn_value = self.value
        self.draws += 1

    def close(self) -> None:
        """Draw the final state and end the line (idempotent)."""
        if self._closed:
            return
        if self.enabled and self._t0 is not None and (self._drawn or self.delay == 0.0):
            self._draw(self._clock())
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
