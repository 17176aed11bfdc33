"""Output paths stay inside the output folder (LANGUAGE.md: an absolute or escaping path is
written to the output folder by its base name, with a warning)."""
from __future__ import annotations

import os

import pytest

from missionseq.io.paths import safe_output_path


@pytest.mark.parametrize("name", ["ReportFile1.txt", "'ReportFile1.txt'", "  EphemerisFile1.eph "])
def test_plain_names_are_kept(tmp_path, name):
    path, warning = safe_output_path(tmp_path, name)
    assert warning is None
    assert path == tmp_path / name.strip().strip("'")


def test_sub_folders_are_kept_and_created(tmp_path):
    path, warning = safe_output_path(tmp_path / "out", "./reports/leo/r.txt")
    assert warning is None
    assert path == tmp_path / "out" / "reports" / "leo" / "r.txt"
    assert path.parent.is_dir()
    path2, _ = safe_output_path(tmp_path / "out", "reports\\win.txt")    # Windows separator
    assert path2 == tmp_path / "out" / "reports" / "win.txt"


@pytest.mark.parametrize("name", [
    "../OutputFiles/reportTruthStateData.txt",      # as in GMAT's own samples
    "a/../../reportTruthStateData.txt",
    "/tmp/reportTruthStateData.txt",
    "C:\\Users\\me\\GMAT\\reportTruthStateData.txt",
    "~/reportTruthStateData.txt",
])
def test_escaping_paths_use_the_base_name_with_a_warning(tmp_path, name):
    path, warning = safe_output_path(tmp_path, name)
    assert path == tmp_path / "reportTruthStateData.txt"
    assert warning is not None and "reportTruthStateData.txt" in warning and name in warning


def test_symlink_out_of_the_folder_is_not_followed(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(outside, out / "link")
    path, warning = safe_output_path(out, "link/r.txt")
    assert path == out / "r.txt" and warning is not None


@pytest.mark.parametrize("name", ["", "   ", "''", "reports/", ".."])
def test_names_without_a_file_are_errors(tmp_path, name):
    with pytest.raises(ValueError):
        safe_output_path(tmp_path, name)
