"""Tests of the gravity-field tables and the GMAT ``.cof`` reader."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from missionseq.dynamics.gravity_field import (
    TABLE_DEGREE,
    GravityFieldError,
    load_gravity_field,
    read_cof,
    table_path,
)

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "gravity"


def test_published_low_degree_values():
    # JGM-2 (Nerem et al. 1994): GM = 398600.4415 km^3/s^2, a = 6378.1363 km, J2 = 1.0826267e-3
    g = load_gravity_field("JGM2", 4, 4)
    assert g.mu == 398600.4415 and g.radius == 6378.1363
    assert g.normalized
    assert g.C[2, 0] == pytest.approx(-4.84165390e-4, rel=1e-12)
    assert -math.sqrt(5.0) * g.C[2, 0] == pytest.approx(1.0826267e-3, rel=1e-7)
    # EGM96 (Lemoine et al. 1998) normalized C20 = -0.484165371736e-3, C22 = 0.243914352398e-5
    e = load_gravity_field("EGM96", 2, 2)
    assert e.C[2, 0] == -0.484165371736e-3
    assert e.C[2, 2] == 0.243914352398e-5
    assert e.S[2, 2] == -0.140016683654e-5
    # LP165P (Konopliv et al. 2001): GM = 4902.801056 km^3/s^2, R = 1738 km, J2 ~ 2.0323e-4
    m = load_gravity_field("LP165P", 2, 2)
    assert m.mu == 4902.801056 and m.radius == 1738.0
    assert -math.sqrt(5.0) * m.C[2, 0] == pytest.approx(2.0323e-4, rel=1e-3)
    assert "LP165P.cof" in m.source and "GMAT" in m.source


def test_truncation_and_shapes():
    g = load_gravity_field("JGM3", 8, 5)
    assert g.C.shape == (9, 9) and g.S.shape == (9, 9)
    assert (g.degree, g.order) == (8, 5)
    assert np.all(g.C[:, 6:] == 0.0) and np.all(g.S[:, 6:] == 0.0)
    assert g.C[8, 5] != 0.0
    assert g.C[0, 0] == 1.0 and np.all(g.C[1] == 0.0)
    full = load_gravity_field("JGM3", TABLE_DEGREE, TABLE_DEGREE)
    np.testing.assert_array_equal(full.C[:9, :6], g.C[:, :6])
    with pytest.raises(ValueError):
        g.C[2, 0] = 0.0  # read-only
    assert load_gravity_field("JGM2", 4, 9).order == 4  # order clamped to degree
    with pytest.raises(GravityFieldError):
        load_gravity_field("JGM2", TABLE_DEGREE + 1, 4)
    with pytest.raises(GravityFieldError):
        load_gravity_field("NoSuchModel", 4, 4)


def test_gmat_potential_file_names_map_to_tables():
    ref = load_gravity_field("JGM2", 4, 4)
    for name in ("JGM2.cof", "../data/gravity/earth/JGM2.cof", "jgm2.cof"):
        g = load_gravity_field(name, 4, 4)
        np.testing.assert_array_equal(g.C, ref.C)
        assert g.name == "JGM-2"
    assert load_gravity_field("EGM96low.cof", 2, 2).name == "EGM-96"
    assert load_gravity_field("LP165P.cof", 2, 2).name == "LP165P"
    assert load_gravity_field("JGM3.cof", 2, 2).name == "JGM-3"


def test_tables_are_small():
    for name in ("JGM2", "JGM3", "EGM96", "LP165P"):
        assert table_path(name).stat().st_size < 100_000


def test_read_user_cof_fixed_columns(tmp_path):
    # columns run together as in GMAT's files ("...e-06-1.4...")
    text = (
        "COMMENT   5\n"
        "CCCCC  TEST : [3x3]   CCCCC\n"
        "POTFIELD  3  3  1 3.98600441500000e+14 6.37813630000000e+06 1.00000000000000e+00\n"
        "RECOEF    2  0   -4.84165390000000e-04\n"
        "RECOEF    2  1   -1.86987640000000e-10 1.19528010000000e-09\n"
        "RECOEF    2  2    2.43908370000000e-06-1.40010930000000e-06\n"
        "RECOEF    3  0    9.57122390000000e-07\n"
        "RECOEF    3  3    1.00000000000000e-07-2.00000000000000e-07\n"
        "END\n"
        "RECOEF    3  1    5.0e-01 5.0e-01\n"
    )
    p = tmp_path / "test.cof"
    p.write_text(text)
    raw = read_cof(p)
    assert (raw.degree, raw.order) == (3, 3)
    assert raw.mu == pytest.approx(398600.4415, rel=1e-15) and raw.radius == pytest.approx(6378.1363, rel=1e-15)
    assert raw.C[2, 2] == 2.43908370e-06 and raw.S[2, 2] == -1.40010930e-06
    assert raw.S[3, 3] == -2.0e-7
    assert raw.C[3, 1] == 0.0  # after END
    g = load_gravity_field(p, 3, 3)
    assert g.C[2, 1] == -1.86987640e-10 and "test.cof" in g.source
    bad = tmp_path / "bad.cof"
    bad.write_text("RECOEF    2  0   -4.8e-04\n")
    with pytest.raises(GravityFieldError):
        read_cof(bad)


@pytest.mark.skipif(not SHARED.is_dir(), reason="GMAT reference data not beside the repository")
@pytest.mark.parametrize(
    "name,cof", [("JGM2", "JGM2.cof"), ("JGM3", "JGM3.cof"), ("EGM96", "EGM96low.cof"), ("LP165P", "LP165P.cof")]
)
def test_tables_reproduce_gmat_files(name, cof):
    raw = read_cof(SHARED / cof)
    g = load_gravity_field(name, TABLE_DEGREE, TABLE_DEGREE)
    assert g.mu == raw.mu and g.radius == raw.radius
    n = TABLE_DEGREE + 1
    np.testing.assert_array_equal(g.C[2:, :], raw.C[2:n, :n])
    np.testing.assert_array_equal(g.S[2:, :], raw.S[2:n, :n])


def test_gmat_data_folder_supplies_files_by_name(tmp_path, monkeypatch):
    # MISSIONSEQ_GMAT_DATA = GMAT's data folder: 'Test50.cof' or '../data/gravity/mars/Test50.cof' is read
    # from <data>/gravity/mars/, and JGM2.cof from GMAT's copy rather than the project's 30x30 table
    folder = tmp_path / "data" / "gravity" / "mars"
    folder.mkdir(parents=True)
    text = ("POTFIELD  2  2  1 4.28283703710000e+13 3.39420000000000e+06 1.00000000000000e+00\n"
            "RECOEF    2  0   -8.75919760273000e-04\n"
            "RECOEF    2  2    1.00000000000000e-05 2.00000000000000e-05\n")
    (folder / "Test50.cof").write_text(text)
    (tmp_path / "data" / "gravity" / "earth").mkdir()
    (tmp_path / "data" / "gravity" / "earth" / "JGM2.cof").write_text(text)
    with pytest.raises(GravityFieldError, match="MISSIONSEQ_GMAT_DATA"):
        load_gravity_field("Test50.cof", 2, 2)
    monkeypatch.setenv("MISSIONSEQ_GMAT_DATA", str(tmp_path / "data"))
    for name in ("Test50.cof", "../data/gravity/mars/TEST50.cof", "JGM2.cof"):
        g = load_gravity_field(name, 2, 2)
        assert g.mu == pytest.approx(42828.370371) and g.C[2, 0] == -8.75919760273e-04, name
        assert g.S[2, 2] == 2.0e-05
