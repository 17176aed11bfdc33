"""missionseq.io: output writers on plain arrays and strings (no spacecraft logic).

* :mod:`.paths` — keep every output inside the run's output folder.
* :mod:`.report` — ``ReportFile`` / ``Report`` in GMAT's text layout.
* :mod:`.oem` — CCSDS OEM 2.0 ephemeris files (write and read).
* :mod:`.plots` — ``XYPlot`` and ``OrbitView`` drawn to image files.
* :mod:`.runjson` — the ``run.json`` record of every run.
* :mod:`.progress` — a terminal progress bar.

Plots import matplotlib; import :mod:`missionseq.io.plots` only where plots are drawn.
"""
from .oem import OEMFile, OEMSegment, OEMWriter, read_oem, read_oem_file, write_oem
from .paths import safe_output_path
from .progress import ProgressBar
from .report import ReportFileWriter, format_array_rows, format_value, parse_delimiter
from .runjson import read_run_json, spacecraft_record, to_jsonable, write_run_json

__all__ = [
    "OEMFile", "OEMSegment", "OEMWriter", "read_oem", "read_oem_file", "write_oem",
    "safe_output_path",
    "ProgressBar",
    "ReportFileWriter", "format_array_rows", "format_value", "parse_delimiter",
    "read_run_json", "spacecraft_record", "to_jsonable", "write_run_json",
]
