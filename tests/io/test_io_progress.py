"""Progress bar drawn on a fake TTY with a fake clock."""
from __future__ import annotations

import io

import pytest

from missionseq.io.progress import ProgressBar, format_duration


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _frames(stream):
    return [f for f in stream.getvalue().split("\r") if f]


def test_known_total_rate_eta_and_final_line():
    out, clock = FakeTTY(), Clock()
    bar = ProgressBar(86400.0, label="Propagate", unit="s", stream=out, clock=clock, width=10)
    bar.set(0.0)
    clock.t += 2.0
    bar.set(43200.0)                     # half way in 2 s: 21600 s/s, 2 s left
    text = _frames(out)[-1]
    assert text.startswith("Propagate |#####.....|  50.0%  43200/86400 s")
    assert "2.16e+04 s/s" in text and "ETA 00:02" in text
    clock.t += 2.0
    bar.set(86400.0)
    bar.close()
    final = out.getvalue().split("\r")[-1]
    assert final.endswith("\n") and "100.0%" in final and "ETA 00:00" in final


def test_redraws_are_throttled_to_10_hz():
    out, clock = FakeTTY(), Clock()
    bar = ProgressBar(1000, label="MC", unit="samples", stream=out, clock=clock)
    for i in range(1000):                # 1000 updates over 1 s of fake time
        clock.t += 0.001
        bar.update(1)
    assert bar.draws <= 12               # <= 10 per second, plus the first and the final one
    assert "1000/1000 samples" in _frames(out)[-1]
    bar.close()
    assert out.getvalue().count("\n") == 1


def test_counts_without_total_and_extras():
    out, clock = FakeTTY(), Clock()
    with ProgressBar(None, label="Iter", stream=out, clock=clock) as bar:
        bar.update(1)
        clock.t += 65.0
        bar.update(4, failed=2)
        text = _frames(out)[-1]
    assert text.startswith("Iter  5  ")
    assert "elapsed 01:05" in text and "failed 2" in text and "%" not in text


def test_shorter_line_blanks_the_longer_one():
    out, clock = FakeTTY(), Clock()
    bar = ProgressBar(None, stream=out, clock=clock, min_interval=0)
    bar.set(1, failed=123456)
    bar.set(2, failed=0)
    first, second = _frames(out)
    assert "failed" not in second
    assert len(second) == len(first) and second.endswith(" ")     # old text blanked out


def test_disabled_when_not_a_tty_or_quiet():
    plain = io.StringIO()
    bar = ProgressBar(10, stream=plain)
    bar.update(10)
    bar.close()
    assert plain.getvalue() == ""
    tty = FakeTTY()
    quiet = ProgressBar(10, stream=tty, quiet=True, enabled=True)
    quiet.update(10)
    quiet.close()
    assert tty.getvalue() == ""
    forced = ProgressBar(10, stream=plain, enabled=True)
    forced.update(10)
    assert "10/10" in plain.getvalue()


def test_resumed_progress_is_not_counted_in_the_rate():
    out, clock = FakeTTY(), Clock()
    bar = ProgressBar(100, stream=out, clock=clock)
    bar.set(90)                          # 90 were done before this run
    clock.t += 10.0
    bar.set(95)
    assert bar.rate() == pytest.approx(0.5)
    assert "ETA 00:10" in _frames(out)[-1]


def test_format_duration_and_bad_total():
    assert format_duration(59.6) == "01:00"
    assert format_duration(3725) == "1:02:05"
    assert format_duration(float("nan")) == "--:--"
    with pytest.raises(ValueError):
        ProgressBar(0)


def test_callback_shape_for_sample_loops():
    out, clock = FakeTTY(), Clock()
    bar = ProgressBar(None, label="MC", unit="samples", stream=out, clock=clock)
    cb = bar.callback()
    cb(0, 200, 0)
    clock.t += 1.0
    cb(200, 200, 3)
    text = _frames(out)[-1]
    assert "200/200 samples" in text and "100.0%" in text and "failed 3" in text
