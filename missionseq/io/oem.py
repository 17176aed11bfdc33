"""CCSDS Orbit Ephemeris Message (OEM 2.0, CCSDS 502.0-B-2), KVN text form: write and read.

The file has one header, then one or more segments, each a metadata block and its data::

    CCSDS_OEM_VERS = 2.0
    COMMENT <header comments>
    CREATION_DATE = 2026-12-12T10:00:00.000
    ORIGINATOR = missionseq

    META_START
    OBJECT_NAME = Sat
    OBJECT_ID = SatId
    CENTER_NAME = Earth
    REF_FRAME = EME2000
    TIME_SYSTEM = UTC
    START_TIME = ...
    USEABLE_START_TIME = ...
    USEABLE_STOP_TIME = ...
    STOP_TIME = ...
    INTERPOLATION = LAGRANGE
    INTERPOLATION_DEGREE = 7
    META_STOP

    COMMENT <data comments>
    2000-01-01T12:00:00.000  7.000000000000000e+03 ...   (epoch x y z vx vy vz; km, km/s)

Keywords come in the standard's order (502.0-B-2 tables 3-2, 3-3). States are written with
17 significant digits (``% .16e``), enough to read back every double exactly; GMAT writes 16
(``% 1.15e``). Epochs are written as given: the caller converts them to ``TIME_SYSTEM``.
"""
from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["OEMSegment", "OEMFile", "OEMWriter", "write_oem", "read_oem", "read_oem_file",
           "gmat_ref_frame", "gmat_center_name", "TIME_SYSTEMS", "INTERPOLATIONS"]

#: TIME_SYSTEM values of 502.0-B-2 annex A that missionseq's time package can produce.
TIME_SYSTEMS = ("UTC", "TAI", "TT", "TDB", "GPS", "UT1", "TCB", "TCG")
#: INTERPOLATION values (502.0-B-2 table 3-3 lists HERMITE, LAGRANGE, LINEAR as examples).
INTERPOLATIONS = ("HERMITE", "LAGRANGE", "LINEAR")

_HEADER_KEYS = ("CCSDS_OEM_VERS", "CREATION_DATE", "ORIGINATOR")
_META_KEYS = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH",
              "TIME_SYSTEM", "START_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME",
              "STOP_TIME", "INTERPOLATION", "INTERPOLATION_DEGREE")
_REQUIRED_META = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM",
                  "START_TIME", "STOP_TIME")

# 502.0-B-2 section 7.5.10: YYYY-MM-DDThh:mm:ss[.d...] or YYYY-DDDThh:mm:ss[.d...], 'Z' allowed.
_EPOCH = re.compile(
    r"^(\d{4})-(?:(\d{2})-(\d{2})|(\d{3}))T(\d{2}):(\d{2}):(\d{2}(?:\.\d*)?)Z?$")


def _epoch_key(text: str) -> tuple[int, int, float]:
    """An ordering key (year, day of year, seconds of day) for a CCSDS epoch string."""
    m = _EPOCH.match(text)
    if not m:
        raise ValueError(f"{text!r} is not a CCSDS epoch (YYYY-MM-DDThh:mm:ss.sss or "
                         "YYYY-DDDThh:mm:ss.sss)")
    year = int(m.group(1))
    if m.group(4) is not None:
        doy = int(m.group(4))
    else:
        doy = _dt.date(year, int(m.group(2)), int(m.group(3))).timetuple().tm_yday
    sec = int(m.group(5)) * 3600 + int(m.group(6)) * 60 + float(m.group(7))
    return year, doy, sec


@dataclass
class OEMSegment:
    """One OEM segment: ephemeris lines with a common metadata block.

    Parameters
    ----------
    epochs : list of str
        CCSDS epochs (``'2026-01-05T12:00:00.000'``), already in the file's ``TIME_SYSTEM``,
        non-decreasing.
    states : ndarray, shape (n, 6)
        Position (km) and velocity (km/s) in ``REF_FRAME`` about ``CENTER_NAME``.
    interpolation : str
        ``'HERMITE'``, ``'LAGRANGE'`` or ``'LINEAR'`` (written upper case).
    degree : int
        ``INTERPOLATION_DEGREE``; written as ``min(degree, n - 1)`` (at least 1), as GMAT does.
    comments : sequence of str
        ``COMMENT`` lines at the start of the data section.
    metadata : dict
        Extra or overriding metadata keywords (``OBJECT_NAME``, ``REF_FRAME``, ...). The reader
        fills it with every keyword of the segment's metadata block.
    """

    epochs: list[str]
    states: np.ndarray
    interpolation: str = "HERMITE"
    degree: int = 7
    comments: Sequence[str] = ()
    metadata: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.epochs = list(self.epochs)
        self.states = np.asarray(self.states, dtype=float)
        if self.states.ndim != 2 or self.states.shape[1] != 6:
            raise ValueError(f"OEM states must have shape (n, 6), got {self.states.shape}")
        if len(self.epochs) != self.states.shape[0]:
            raise ValueError(f"{len(self.epochs)} epochs for {self.states.shape[0]} states")


@dataclass
class OEMFile:
    """A whole OEM as read: header keywords, header comments and segments."""

    header: dict[str, str]
    comments: list[str]
    segments: list[OEMSegment]


def gmat_ref_frame(axes: str, origin: str) -> str:
    """The ``REF_FRAME`` GMAT writes for a coordinate system's axes.

    Follows GMAT's ``EphemWriterCCSDS::WriteCcsdsOemMetaData``: ``MJ2000Eq`` is ``EME2000``
    about any origin; about the Earth ``ICRF`` is ``ICRF``, ``TODEq`` is ``TOD``, ``BodyFixed``
    is ``TDR`` and ``MJ2000Ec`` stays ``MJ2000Ec``; ``ObjectReferenced`` stays as it is.

    Raises
    ------
    ValueError
        For other axes (GMAT refuses them too).
    """
    if axes == "MJ2000Eq":
        return "EME2000"
    if axes == "ObjectReferenced":
        return "ObjectReferenced"
    earth = {"ICRF": "ICRF", "TODEq": "TOD", "BodyFixed": "TDR", "MJ2000Ec": "MJ2000Ec"}
    if origin == "Earth" and axes in earth:
        return earth[axes]
    raise ValueError(f"axes of type {axes} cannot be written to a CCSDS OEM about {origin}")


def gmat_center_name(origin: str) -> str:
    """``CENTER_NAME`` for a GMAT origin (GMAT writes ``Luna`` as ``Moon``)."""
    return "Moon" if origin == "Luna" else origin


def _check_segment(seg: OEMSegment) -> None:
    keys = [_epoch_key(e) for e in seg.epochs]
    if not keys:
        raise ValueError("an OEM segment needs at least one ephemeris line")
    for a, b, ta, tb in zip(keys, keys[1:], seg.epochs, seg.epochs[1:]):
        if b < a:
            raise ValueError(f"OEM epochs must not decrease: {tb} follows {ta}")
    if not np.all(np.isfinite(seg.states)):
        raise ValueError("OEM states must be finite")
    if seg.interpolation.upper() not in INTERPOLATIONS:
        raise ValueError(f"INTERPOLATION must be one of {INTERPOLATIONS}, "
                         f"got {seg.interpolation!r}")


def _kvn(key: str, value: object) -> str:
    return f"{key:<20} = {value}"


def _comment_lines(comments: Iterable[str]) -> list[str]:
    out = []
    for c in comments:
        for line in str(c).splitlines() or [""]:
            out.append(f"COMMENT {line}".rstrip())
    return out


def _header_lines(originator: str, comments: Sequence[str],
                  creation_date: str | None) -> list[str]:
    if creation_date is None:
        creation_date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3]
    return ([_kvn("CCSDS_OEM_VERS", "2.0")] + _comment_lines(comments)
            + [_kvn("CREATION_DATE", creation_date), _kvn("ORIGINATOR", originator)])


def _segment_lines(seg: OEMSegment, base: dict[str, str]) -> list[str]:
    """The lines of one segment (blank line, metadata block, comments, data); validates."""
    _check_segment(seg)
    n = len(seg.epochs)
    meta = dict(base)
    meta.update({
        "START_TIME": seg.epochs[0], "USEABLE_START_TIME": seg.epochs[0],
        "USEABLE_STOP_TIME": seg.epochs[-1], "STOP_TIME": seg.epochs[-1],
        "INTERPOLATION": seg.interpolation.upper(),
        "INTERPOLATION_DEGREE": str(max(1, min(int(seg.degree), n - 1))),
    })
    meta.update({k.upper(): str(v) for k, v in seg.metadata.items()})
    for key in _REQUIRED_META:
        if not str(meta.get(key, "")).strip():
            raise ValueError(f"OEM metadata {key} must not be empty")
    unknown = [k for k in meta if k not in _META_KEYS]
    if unknown:
        raise ValueError(f"unknown OEM metadata keywords: {unknown}")
    if meta["TIME_SYSTEM"].upper() not in TIME_SYSTEMS:
        raise ValueError(f"TIME_SYSTEM must be one of {TIME_SYSTEMS}, "
                         f"got {meta['TIME_SYSTEM']!r}")
    lines = ["", "META_START"]
    lines += [_kvn(k, meta[k]) for k in _META_KEYS if k in meta]
    lines += ["META_STOP", ""]
    lines += _comment_lines(seg.comments)
    for epoch, s in zip(seg.epochs, seg.states):
        lines.append(epoch + "".join(f"  {x: .16e}" for x in s))
    return lines


def _base_meta(object_name: str, object_id: str, center_name: str, ref_frame: str,
               time_system: str) -> dict[str, str]:
    return {"OBJECT_NAME": object_name, "OBJECT_ID": object_id, "CENTER_NAME": center_name,
            "REF_FRAME": ref_frame, "TIME_SYSTEM": time_system.upper()}


def write_oem(path: Path | str, *, object_name: str, object_id: str, center_name: str,
              ref_frame: str, time_system: str, segments: Sequence[OEMSegment],
              originator: str = "missionseq", comments: Sequence[str] = (),
              creation_date: str | None = None) -> Path:
    """Write an OEM 2.0 file (KVN) in one go; nothing is written if any segment is invalid.

    Parameters
    ----------
    path : Path or str
        Output file (overwritten).
    object_name, object_id : str
        ``OBJECT_NAME`` (the spacecraft's name) and ``OBJECT_ID`` (GMAT: ``Spacecraft.Id``).
    center_name : str
        ``CENTER_NAME`` (``'Earth'``, ``'Moon'``, ...; see :func:`gmat_center_name`).
    ref_frame : str
        ``REF_FRAME`` (``'EME2000'``, ``'ICRF'``, ...; see :func:`gmat_ref_frame`).
    time_system : str
        ``TIME_SYSTEM``, one of :data:`TIME_SYSTEMS`; the epochs must already be in it.
    segments : sequence of OEMSegment
        At least one. A segment's ``metadata`` overrides the keywords above for that segment.
    originator : str
        ``ORIGINATOR``.
    comments : sequence of str
        Header ``COMMENT`` lines.
    creation_date : str, optional
        ``CREATION_DATE``; default: now, UTC, to the millisecond.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        For no segment, an unknown time system, decreasing or malformed epochs, non-finite
        states, an unknown interpolation or metadata keyword, or an empty required keyword.
    """
    if not segments:
        raise ValueError("an OEM needs at least one segment")
    base = _base_meta(object_name, object_id, center_name, ref_frame, time_system)
    lines = _header_lines(originator, comments, creation_date)
    for seg in segments:
        lines += _segment_lines(seg, base)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out


class OEMWriter:
    """Write an OEM while a run goes on: states are added one by one and each segment is
    written (and flushed) as soon as it ends, so a crashed run keeps its finished segments.

    Parameters
    ----------
    path : Path or str
        Output file; created (and an old one replaced) when the first segment is written.
    object_name, object_id, center_name, ref_frame, time_system, originator, comments, \
creation_date
        As for :func:`write_oem`.
    interpolation : str
        ``INTERPOLATION`` of the segments (``'LAGRANGE'`` is GMAT's default).
    degree : int
        ``INTERPOLATION_DEGREE`` (GMAT's ``InterpolationOrder``, default 7).

    Examples
    --------
    >>> with OEMWriter(p, object_name="Sat", object_id="1", center_name="Earth",
    ...                ref_frame="EME2000", time_system="UTC") as w:   # doctest: +SKIP
    ...     w.add("2026-01-01T00:00:00.000", state0)
    ...     w.new_segment(comments=["after burn TOI"])       # IncludeEventBoundaries
    ...     w.add("2026-01-01T00:10:00.000", state1)
    """

    def __init__(self, path: Path | str, *, object_name: str, object_id: str,
                 center_name: str, ref_frame: str, time_system: str,
                 originator: str = "missionseq", comments: Sequence[str] = (),
                 interpolation: str = "LAGRANGE", degree: int = 7,
                 creation_date: str | None = None) -> None:
        self.path = Path(path)
        self._base = _base_meta(object_name, object_id, center_name, ref_frame, time_system)
        if self._base["TIME_SYSTEM"] not in TIME_SYSTEMS:
            raise ValueError(f"TIME_SYSTEM must be one of {TIME_SYSTEMS}, got {time_system!r}")
        self._header = _header_lines(originator, comments, creation_date)
        self.interpolation = interpolation
        self.degree = int(degree)
        self.segments_written = 0
        self._epochs: list[str] = []
        self._states: list[np.ndarray] = []
        self._comments: Sequence[str] = ()
        self._metadata: dict[str, str] = {}
        self._closed = False

    def add(self, epoch: str, state: Sequence[float] | np.ndarray) -> None:
        """Add one ephemeris line: a CCSDS epoch string and a (6,) state in km, km/s."""
        if self._closed:
            raise ValueError(f"OEM writer for {self.path} is closed")
        s = np.asarray(state, dtype=float).ravel()
        if s.shape != (6,):
            raise ValueError(f"an OEM state has 6 elements, got {s.shape}")
        self._epochs.append(epoch)
        self._states.append(s)

    def _flush_segment(self) -> None:
        if not self._epochs:
            return
        seg = OEMSegment(self._epochs, np.array(self._states), self.interpolation,
                         self.degree, self._comments, dict(self._metadata))
        lines = _segment_lines(seg, self._base)
        if self.segments_written == 0:
            lines = self._header + lines
            self.path.parent.mkdir(parents=True, exist_ok=True)
            mode = "w"
        else:
            mode = "a"
        with open(self.path, mode, encoding="utf-8", newline="\n") as fh:
            fh.write("\n".join(lines) + "\n")
        self.segments_written += 1
        self._epochs, self._states = [], []

    def new_segment(self, *, comments: Sequence[str] = (),
                    metadata: dict[str, str] | None = None) -> None:
        """End the current segment (written now) and start another with these data comments
        and metadata overrides."""
        self._flush_segment()
        self._comments = tuple(comments)
        self._metadata = dict(metadata or {})

    def close(self) -> None:
        """Write the last segment (idempotent). A writer that never got a state writes no file."""
        if not self._closed:
            self._flush_segment()
            self._closed = True

    def __enter__(self) -> "OEMWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _split_kvn(line: str, where: str) -> tuple[str, str]:
    if "=" not in line:
        raise ValueError(f"{where}: expected KEY = value, got {line!r}")
    key, value = line.split("=", 1)
    return key.strip().upper(), value.strip()


def read_oem_file(path: Path | str) -> OEMFile:
    """Read an OEM (versions 1.0 and 2.0, KVN) with its header.

    Covariance blocks (``COVARIANCE_START`` ... ``COVARIANCE_STOP``) are skipped. Data lines
    with 9 numbers (with accelerations) keep the first six.

    Raises
    ------
    ValueError
        With the line number, for anything that is not a well-formed OEM.
    """
    text = Path(path).read_text(encoding="utf-8")
    header: dict[str, str] = {}
    header_comments: list[str] = []
    segments: list[OEMSegment] = []
    state = "header"
    meta: dict[str, str] = {}
    data_comments: list[str] = []
    epochs: list[str] = []
    rows: list[list[float]] = []

    def finish() -> None:
        if state in ("data", "cov"):
            segments.append(OEMSegment(
                epochs=list(epochs), states=np.array(rows, dtype=float).reshape(-1, 6),
                interpolation=meta.get("INTERPOLATION", "HERMITE"),
                degree=int(meta.get("INTERPOLATION_DEGREE", "1")),
                comments=tuple(data_comments), metadata=dict(meta)))

    for number, raw in enumerate(text.splitlines(), start=1):
        where = f"{path}:{number}"
        line = raw.strip()
        if not line:
            continue
        word = line.split(None, 1)[0].upper()
        if word == "COMMENT":
            comment = line[len("COMMENT"):].strip()
            if state == "header":
                header_comments.append(comment)
            elif state == "data" and not epochs:
                data_comments.append(comment)
            continue
        if state == "cov":
            if word == "COVARIANCE_STOP":
                state = "data"
            continue
        if word == "META_START":
            finish()
            state, meta, data_comments, epochs, rows = "meta", {}, [], [], []
            continue
        if state == "header":
            key, value = _split_kvn(line, where)
            header[key] = value
        elif state == "meta":
            if word == "META_STOP":
                missing = [k for k in _REQUIRED_META if k not in meta]
                if missing:
                    raise ValueError(f"{where}: metadata is missing {missing}")
                state = "data"
            else:
                key, value = _split_kvn(line, where)
                meta[key] = value
        elif word == "COVARIANCE_START":
            state = "cov"
        else:
            fields = line.split()
            if len(fields) not in (7, 10):
                raise ValueError(f"{where}: an ephemeris line has an epoch and 6 (or 9) "
                                 f"numbers, got {len(fields)} fields")
            _epoch_key(fields[0])
            try:
                rows.append([float(x) for x in fields[1:7]])
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from exc
            epochs.append(fields[0])
    if state == "meta":
        raise ValueError(f"{path}: metadata block without META_STOP")
    if "CCSDS_OEM_VERS" not in header:
        raise ValueError(f"{path}: not an OEM (no CCSDS_OEM_VERS)")
    finish()
    return OEMFile(header=header, comments=header_comments, segments=segments)


def read_oem(path: Path | str) -> list[OEMSegment]:
    """Read the segments of an OEM file (see :func:`read_oem_file` for the header too).

    Returns
    -------
    list of OEMSegment
        Each with ``metadata`` holding its metadata keywords (``OBJECT_NAME``, ``REF_FRAME``,
        ``TIME_SYSTEM``, ...), ``states`` shape (n, 6) in km and km/s.
    """
    return read_oem_file(path).segments
