"""Coordinate systems, libration points and epochs in scripts, against outside truth.

Truth comes from jplephem (DE421 evaluated by its own code), erfa (Earth rotation, obliquity,
time scales) and closed-form conics / CR3BP equilibria computed here; missionseq only runs the
script and reports ``run.json`` / ReportFile / OEM values.
"""
from __future__ import annotations

import erfa
import numpy as np
import pytest
from scipy.optimize import brentq

import missionseq
from missionseq.io.oem import read_oem
from missionseq.lang.diagnostics import ScriptError

DAY = 86400.0
MU_SUN, MU_EARTH, MU_MOON = 132712440017.99, 398600.4415, 4902.8005821478  # GMAT defaults
EPOCH = "15 Jun 2017 03:25:45.123"  # UTC
#: A TDBModJulian epoch on a 2**-24 day lattice: jplephem evaluates it without rounding the time
#: (an arbitrary float epoch costs jplephem ~0.6 us, i.e. 2e-5 km of the Earth's heliocentric motion).
LATTICE_MJD = 27919.5 + 10000 / 2**24


# ----------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def jpl():
    from jplephem.ephem import Ephemeris
    import de421

    return Ephemeris(de421)


def _split(t: float) -> tuple[float, float]:
    """TDB seconds past J2000 -> (jd, frac) carrying full precision."""
    days = np.floor(t / DAY)
    return 2451545.0 + days, (t - days * DAY) / DAY


def moon_from_earth(jpl, t):
    """Geocentric Moon (km, km/s) at TDB seconds past J2000 (jplephem)."""
    p, v = jpl.position_and_velocity("moon", *_split(t))
    return np.concatenate([p.ravel(), v.ravel() / DAY])


def earth_from_sun(jpl, t):
    """Heliocentric Earth (km, km/s): EMB - earth_share * Moon - Sun."""
    jd = _split(t)
    pb, vb = jpl.position_and_velocity("earthmoon", *jd)
    pm, vm = jpl.position_and_velocity("moon", *jd)
    ps, vs = jpl.position_and_velocity("sun", *jd)
    r = (pb - jpl.earth_share * pm - ps).ravel()
    v = (vb - jpl.earth_share * vm - vs).ravel() / DAY
    return np.concatenate([r, v])


def kepler_to_cartesian(a, e, i, raan, aop, ta, mu):
    """Textbook perifocal conversion (angles in degrees)."""
    i, raan, aop, ta = np.radians([i, raan, aop, ta])
    p = a * (1 - e * e)
    r_pf = p / (1 + e * np.cos(ta)) * np.array([np.cos(ta), np.sin(ta), 0.0])
    v_pf = np.sqrt(mu / p) * np.array([-np.sin(ta), e + np.cos(ta), 0.0])

    def rz(x):
        return np.array([[np.cos(x), -np.sin(x), 0], [np.sin(x), np.cos(x), 0], [0, 0, 1]])

    def rx(x):
        return np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])

    Q = rz(raan) @ rx(i) @ rz(aop)
    return np.concatenate([Q @ r_pf, Q @ v_pf])


def run(tmp_path, text: str, name: str = "m"):
    script = tmp_path / f"{name}.mission"
    script.write_text(text)
    out = tmp_path / f"out_{name}"
    return missionseq.load(script).run(out=out), out


def report(*items: str) -> str:
    """A ReportFile R (17 digits) and a mission sequence reporting ``items`` once."""
    return "Create ReportFile R;\nR.Precision = 17;\nBeginMissionSequence;\nReport R " + " ".join(items) + ";\n"


def report_values(path) -> np.ndarray:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    return np.array([[float(x) for x in ln.split()] for ln in lines[1:]])


def sat(state: str, cs: str = "EarthMJ2000Eq", name: str = "Sat", lattice: bool = False) -> str:
    epoch = f"TDBModJulian;\n{name}.Epoch = {LATTICE_MJD!r}" if lattice else f"UTCGregorian;\n{name}.Epoch = '{EPOCH}'"
    lines = [f"Create Spacecraft {name};", f"{name}.DateFormat = {epoch};", f"{name}.CoordinateSystem = {cs};"]
    for item in state.split(","):
        k, v = item.split("=")
        lines.append(f"{name}.{k.strip()} = {v.strip()};")
    return "\n".join(lines) + "\n"


CART = "X = 1200000.5, Y = -35000.25, Z = 4200.125, VX = 0.012, VY = -0.31, VZ = 0.02"
LEO = "X = 6800.5, Y = -1200.25, Z = 2400.125, VX = 1.2, VY = 6.9, VZ = 2.1"


def object_referenced(name: str, primary: str, secondary: str, **axes: str) -> str:
    """An Earth-origin ObjectReferenced CoordinateSystem resource, e.g. ``XAxis="R", ZAxis="N"``."""
    fields = {"Origin": "Earth", "Axes": "ObjectReferenced", "Primary": primary, "Secondary": secondary, **axes}
    return f"Create CoordinateSystem {name};\n" + "".join(f"{name}.{k} = {v};\n" for k, v in fields.items())


SUN_EARTH_ROT = object_referenced("SunEarthRot", "Sun", "Earth", XAxis="R", ZAxis="N")
LUNA_CS = """Create CoordinateSystem LunaMJ2000Eq;
LunaMJ2000Eq.Origin = Luna;
LunaMJ2000Eq.Axes = MJ2000Eq;
"""


def _state(results, name="Sat"):
    return np.array(results["spacecraft"][name]["state"]), results["spacecraft"][name]["epoch_tdb_seconds_past_j2000"]


# ----------------------------------------------------------------------------- tests
def test_sun_earth_rotating_state_round_trips_through_the_internal_frame(tmp_path, jpl):
    results, _ = run(tmp_path, SUN_EARTH_ROT + sat(CART, "SunEarthRot", lattice=True) + "BeginMissionSequence;\n")
    icrf, t = _state(results)
    # independent rotating frame: x = r^, z = (r x v)^, y = z x x; rates with zero acceleration
    es = earth_from_sun(jpl, t)
    r, v = es[:3], es[3:]
    x = r / np.linalg.norm(r)
    z = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    y = np.cross(z, x)
    xd = (v - x * (x @ v)) / np.linalg.norm(r)
    R = np.array([x, y, z])
    Rd = np.array([xd, np.cross(z, xd), np.zeros(3)])
    back = np.concatenate([R @ icrf[:3], R @ icrf[3:] + Rd @ icrf[:3]])
    given = np.array([1200000.5, -35000.25, 4200.125, 0.012, -0.31, 0.02])
    assert np.max(np.abs(back[:3] - given[:3])) < 1e-9
    assert np.max(np.abs(back[3:] - given[3:])) < 1e-12
    # the frame does rotate: the ICRF velocity differs from the rotating one by omega x r (~0.24 km/s)
    assert np.linalg.norm(icrf[3:] - R.T @ given[3:]) > 0.1


def test_luna_mj2000eq_state_is_earth_state_minus_de421_moon(tmp_path, jpl):
    results, _ = run(tmp_path, LUNA_CS + sat(LEO, "LunaMJ2000Eq", lattice=True) + "BeginMissionSequence;\n")
    icrf, t = _state(results)
    rel = icrf - moon_from_earth(jpl, t)
    given = np.array([6800.5, -1200.25, 2400.125, 1.2, 6.9, 2.1])
    assert np.max(np.abs(rel[:3] - given[:3])) < 1e-6
    assert np.max(np.abs(rel[3:] - given[3:])) < 1e-9


def test_keplerian_elements_in_a_luna_centred_system(tmp_path, jpl):
    text = (LUNA_CS + sat("SMA = 2500, ECC = 0.2, INC = 35, RAAN = 120, AOP = 60, TA = 45", "LunaMJ2000Eq", lattice=True)
            + report("Sat.Luna.SMA", "Sat.Luna.ECC", "Sat.LunaMJ2000Eq.INC", "Sat.LunaMJ2000Eq.RAAN", "Sat.Luna.TA",
                     "Sat.Earth.SMA"))
    results, out = run(tmp_path, text)
    icrf, t = _state(results)
    expected = kepler_to_cartesian(2500, 0.2, 35, 120, 60, 45, MU_MOON)
    rel = icrf - moon_from_earth(jpl, t)
    assert np.max(np.abs(rel[:3] - expected[:3])) < 1e-6
    assert np.max(np.abs(rel[3:] - expected[3:])) < 1e-9
    sma, ecc, inc, raan, ta, sma_earth = report_values(out / "R.txt")[0]
    assert sma == pytest.approx(2500, abs=1e-8) and ecc == pytest.approx(0.2, abs=1e-12)
    assert inc == pytest.approx(35, abs=1e-10) and raan == pytest.approx(120, abs=1e-10)
    assert ta == pytest.approx(45, abs=1e-10)
    # the body-dependent SMA about the Earth uses the geocentric state (vis-viva)
    r, v = icrf[:3], icrf[3:]
    assert sma_earth == pytest.approx(1.0 / (2 / np.linalg.norm(r) - v @ v / MU_EARTH), rel=1e-12)


def test_ecliptic_components_are_the_obliquity_rotation(tmp_path):
    text = sat(LEO) + report(*(f"Sat.EarthMJ2000Ec.{k}" for k in ("X", "Y", "Z", "VY", "VZ")))
    results, out = run(tmp_path, text)
    icrf, _ = _state(results)
    x, y, z, vy, vz = report_values(out / "R.txt")[0]
    # GMAT's MJ2000Ec rotates by 23.43929111 deg: the IAU 1976 obliquity (erfa.obl80 at J2000,
    # 84381.448" = 23.439291111... deg) truncated, 2e-11 rad (0.1 m here) away from it
    for eps, tol in ((np.radians(23.43929111), 1e-9), (erfa.obl80(2451545.0, 0.0), 1e-6)):
        c, s = np.cos(eps), np.sin(eps)
        M = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
        r_ec, v_ec = M @ icrf[:3], M @ icrf[3:]
        assert np.allclose([x, y, z], r_ec, atol=tol, rtol=0)
        assert np.allclose([vy, vz], v_ec[1:], atol=tol * 1e-3, rtol=0)
    assert abs(z - icrf[2]) > 100.0  # a real rotation


def test_earth_fixed_components_match_erfa_c2t06a(tmp_path):
    text = sat(LEO) + report(*(f"Sat.EarthFixed.{k}" for k in ("X", "Y", "Z", "VX", "VY", "VZ")))
    results, out = run(tmp_path, text)
    icrf, _ = _state(results)
    u1, u2 = erfa.dtf2d("UTC", 2017, 6, 15, 3, 25, 45.123)
    tt1, tt2 = erfa.taitt(*erfa.utctai(u1, u2))

    def c2t(dt):  # UT1 = UTC and no polar motion, as the frames package documents
        return erfa.c2t06a(tt1, tt2 + dt / DAY, u1, u2 + dt / DAY, 0.0, 0.0)

    R = c2t(0.0)
    Rd = (c2t(1.0) - c2t(-1.0)) / 2.0
    got = report_values(out / "R.txt")[0]
    assert np.max(np.abs(got[:3] - R @ icrf[:3])) < 1e-6
    assert np.max(np.abs(got[3:] - (R @ icrf[3:] + Rd @ icrf[:3]))) < 1e-8


def test_ephemeris_file_in_a_luna_centred_frame(tmp_path, jpl):
    text = (LUNA_CS + sat("SMA = 2500, ECC = 0.05, INC = 30, RAAN = 10, AOP = 20, TA = 0", "LunaMJ2000Eq")
            + """Create ForceModel LunaFM;
LunaFM.CentralBody = Luna;
LunaFM.PointMasses = {Luna, Earth, Sun};
Create Propagator LP;
LP.FM = LunaFM;
LP.MaxStep = 300;
Create EphemerisFile Eph;
Eph.Spacecraft = Sat;
Eph.Filename = 'luna.oem';
Eph.CoordinateSystem = LunaMJ2000Eq;
BeginMissionSequence;
Propagate LP(Sat) {Sat.ElapsedSecs = 3600};
""")
    results, out = run(tmp_path, text)
    (seg,) = read_oem(out / "luna.oem")
    assert seg.metadata["CENTER_NAME"] == "Moon" and seg.metadata["REF_FRAME"] == "EME2000"
    assert len(seg.states) > 5
    first = kepler_to_cartesian(2500, 0.05, 30, 10, 20, 0, MU_MOON)
    assert np.max(np.abs(seg.states[0, :3] - first[:3])) < 1e-6
    icrf, t = _state(results)
    last = icrf - moon_from_earth(jpl, t)
    assert np.max(np.abs(seg.states[-1, :3] - last[:3])) < 1e-6
    assert np.max(np.abs(seg.states[-1, 3:] - last[3:])) < 1e-9
    radii = np.linalg.norm(seg.states[:, :3], axis=1)
    assert np.all((radii > 2500 * 0.95 - 1) & (radii < 2500 * 1.05 + 1))  # stays on the lunar orbit


ESL1 = """Create LibrationPoint ESL1;
ESL1.Primary = Sun;
ESL1.Secondary = Earth;
ESL1.Point = L1;
Create CoordinateSystem L1Frame;
L1Frame.Origin = ESL1;
L1Frame.Axes = MJ2000Eq;
"""


def test_libration_point_origin_matches_the_cr3bp_equilibrium(tmp_path, jpl):
    text = ESL1 + sat("X = 1000, Y = -2000, Z = 300, VX = 0.01, VY = 0.2, VZ = -0.03", "L1Frame", lattice=True) + \
        report("Sat.L1Frame.X", "Sat.L1Frame.VY")
    results, out = run(tmp_path, text)
    icrf, t = _state(results)
    mu = MU_EARTH / (MU_SUN + MU_EARTH)

    def fx(x):  # rotating-frame x-acceleration on the Sun-Earth line, barycentric units
        return x - (1 - mu) * (x + mu) / abs(x + mu) ** 3 - mu * (x - 1 + mu) / abs(x - 1 + mu) ** 3

    gamma = (1 - mu) - brentq(fx, 0.5, 1 - mu - 1e-6, xtol=1e-15)
    l1_from_earth = -gamma * earth_from_sun(jpl, t)  # collinear point: (1 - gamma) of the Sun->Earth state
    rel = icrf - l1_from_earth
    assert np.max(np.abs(rel[:3] - [1000, -2000, 300])) < 1e-4
    assert np.max(np.abs(rel[3:] - [0.01, 0.2, -0.03])) < 1e-9
    assert 1.4e6 < np.linalg.norm(l1_from_earth[:3]) < 1.6e6
    x, vy = report_values(out / "R.txt")[0]
    assert x == pytest.approx(1000, abs=1e-6) and vy == pytest.approx(0.2, abs=1e-12)


def test_keplerian_elements_about_a_libration_point_are_refused(tmp_path):
    with pytest.raises(ScriptError) as exc:
        run(tmp_path, ESL1 + sat("SMA = 7000, ECC = 0.01", "L1Frame") + "BeginMissionSequence;\n")
    (d,) = exc.value.diagnostics
    assert d.code == "E105" and "ESL1" in d.message and "celestial-body origin" in d.message


def test_impulsive_burn_components_in_a_coordinate_system(tmp_path):
    dv = np.array([0.1, -0.05, 0.02])
    eps = np.radians(23.43929111)  # GMAT's MJ2000Ec obliquity
    c, s = np.cos(eps), np.sin(eps)
    dv_ec = np.array([[1, 0, 0], [0, c, s], [0, -s, c]]) @ dv
    text = (sat(LEO, name="A") + sat(LEO, name="B") + sat(LEO, name="C") + sat(LEO, name="D")
            + object_referenced("AlongC", "Earth", "C", XAxis="V", YAxis="N") + """
Create ImpulsiveBurn Eq;
Eq.CoordinateSystem = EarthMJ2000Eq;
Create ImpulsiveBurn Ec;
Ec.CoordinateSystem = EarthMJ2000Ec;
Create ImpulsiveBurn OR;
OR.CoordinateSystem = AlongC;
Create ImpulsiveBurn VNB;
VNB.Axes = VNB;
""" + "".join(f"{b}.Element{i + 1} = {float(x)!r};\n" for b, vec in (("Eq", dv), ("Ec", dv_ec), ("OR", dv), ("VNB", dv))
               for i, x in enumerate(vec)) + """BeginMissionSequence;
Maneuver Eq(A);
Maneuver Ec(B);
Maneuver OR(C);
Maneuver VNB(D);
""")
    results, _ = run(tmp_path, text)
    s0 = np.array([6800.5, -1200.25, 2400.125, 1.2, 6.9, 2.1])
    a, b, cc, d = (_state(results, n)[0] for n in "ABCD")
    assert np.allclose(a, s0 + np.r_[0, 0, 0, dv], atol=1e-14, rtol=0)
    assert np.allclose(b, a, atol=1e-14, rtol=0)  # ecliptic components rotated back to the equator
    # ObjectReferenced X = V, Y = N about the spacecraft itself is the VNB triad (GMAT's definition)
    r, v = s0[:3], s0[3:]
    x = v / np.linalg.norm(v)
    n = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    vnb = np.column_stack([x, n, np.cross(x, n)]) @ dv
    assert np.allclose(cc[3:], v + vnb, atol=1e-14, rtol=0)
    assert np.allclose(d, cc, atol=1e-14, rtol=0)


def _erfa_epochs():
    """The instant EPOCH (UTC) in every GMAT format, from erfa: {format: value}."""
    u1, u2 = erfa.dtf2d("UTC", 2017, 6, 15, 3, 25, 45.123)
    tai = erfa.utctai(u1, u2)
    tt = erfa.taitt(*tai)
    tdb = (tt[0], tt[1] + erfa.dtdb(tt[0], tt[1], 0.0, 0.0, 0.0, 0.0) / DAY)
    a1 = (tai[0], tai[1] + 0.0343817 / DAY)
    scales = {"UTC": (u1, u2), "TAI": tai, "A1": a1, "TT": tt, "TDB": tdb}
    months = "Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split()
    out = {}
    for name, (j1, j2) in scales.items():
        out[f"{name}ModJulian"] = (j1 - 2430000.0) + j2
        y, m, d, (hh, mm, ss, frac) = erfa.d2dtf("UTC" if name == "UTC" else "TAI", 9, j1, j2)
        out[f"{name}Gregorian"] = f"{d:02d} {months[m - 1]} {y} {hh:02d}:{mm:02d}:{ss:02d}.{frac:09d}"
    tdb_seconds = ((tdb[0] - 2451545.0) + tdb[1]) * DAY
    return out, tdb_seconds


def test_every_epoch_format_gives_the_same_tdb_epoch(tmp_path):
    epochs, tdb_seconds = _erfa_epochs()
    assert len(epochs) == 10
    got = {}
    for fmt, value in epochs.items():
        lit = f"'{value}'" if isinstance(value, str) else repr(float(value))
        text = (f"Create Spacecraft Sat;\nSat.DateFormat = {fmt};\nSat.Epoch = {lit};\n"
                "BeginMissionSequence;\n")
        results, _ = run(tmp_path, text, name=fmt)
        got[fmt] = results["spacecraft"]["Sat"]["epoch_tdb_seconds_past_j2000"]
    for fmt, t in got.items():
        assert abs(t - tdb_seconds) < 1e-6, (fmt, t - tdb_seconds)


def test_earth_only_script_does_not_load_the_ephemeris(tmp_path):
    from missionseq.interp.run import run_checked
    from missionseq.lang.checker import check
    from missionseq.lang.parser import parse_file

    def no_ephemeris():
        raise AssertionError("the ephemeris was loaded")

    text = (sat(LEO) + "Create Propagator P;\nCreate ReportFile R;\nR.Precision = 17;\n"
            "Create EphemerisFile E;\nE.Spacecraft = Sat;\nE.CoordinateSystem = EarthFixed;\n"
            "BeginMissionSequence;\nPropagate P(Sat) {Sat.ElapsedSecs = 600};\n"
            "Report R Sat.EarthFixed.X Sat.EarthMJ2000Ec.Z Sat.Earth.Altitude;\n")
    script = tmp_path / "earth.mission"
    script.write_text(text)
    results = run_checked(check(parse_file(script)), tmp_path / "out", quiet=True, progress=False,
                          ephemeris_factory=no_ephemeris)
    assert results["status"] == "completed"
    (seg,) = read_oem(tmp_path / "out" / "E.oem")
    assert seg.metadata["REF_FRAME"] == "TDR" and seg.metadata["CENTER_NAME"] == "Earth"


def _service(tmp_path, text: str):
    from missionseq.ephem import DE421Ephemeris
    from missionseq.interp.build import body_constants, collect, initial_world
    from missionseq.interp.frames_adapter import FrameService
    from missionseq.lang.checker import check
    from missionseq.lang.parser import parse_file

    script = tmp_path / "svc.mission"
    script.write_text(text)
    res = collect(check(parse_file(script)))
    frames = FrameService(res, body_constants(res), DE421Ephemeris)
    return frames, initial_world(res, frames)


def test_conversions_and_parameters_are_vectorized_over_states_and_epochs(tmp_path):
    from missionseq.interp.params import orbit_values
    from missionseq.model.parameters import ParamRef

    frames, _ = _service(tmp_path, SUN_EARTH_ROT + ESL1 + LUNA_CS + sat(LEO) + "BeginMissionSequence;\n")
    rng = np.random.default_rng(7)
    k = 40
    t = 5.5e8 + np.sort(rng.uniform(0, 30 * DAY, k))
    rv = np.hstack([rng.normal(0, 2e5, (k, 3)), rng.normal(0, 1, (k, 3))])
    for cs in ("SunEarthRot", "L1Frame", "LunaMJ2000Eq", "EarthFixed", "EarthMJ2000Ec"):
        many = frames.from_internal(rv, t, cs)
        one = np.array([frames.from_internal(rv[i], t[i], cs) for i in range(k)])
        assert many.shape == (k, 6) and np.allclose(many, one, rtol=1e-14, atol=1e-9), cs
        assert np.allclose(frames.to_internal(many, t, cs), rv, rtol=1e-13, atol=1e-7), cs
    for ref in (ParamRef("sc", "Sat", "Spacecraft", "VX", "SunEarthRot"),
                ParamRef("sc", "Sat", "Spacecraft", "SMA", "Luna"),
                ParamRef("sc", "Sat", "Spacecraft", "Altitude", "Earth")):
        many = orbit_values(ref, t, rv, frames)
        one = [orbit_values(ref, t[i:i + 1], rv[i:i + 1], frames)[0] for i in range(k)]
        assert many.shape == (k,) and np.allclose(many, one, rtol=1e-13), ref.name


def test_finite_burn_directions_rotate_only_for_non_rotating_axes(tmp_path):
    from missionseq.lang.diagnostics import RunError

    frames, _ = _service(tmp_path, SUN_EARTH_ROT + sat(LEO) + "BeginMissionSequence;\n")
    eps = np.radians(23.43929111)
    d_ec = np.array([0.3, -0.4, 0.5])
    c, s = np.cos(eps), np.sin(eps)
    d_eq = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ d_ec  # ecliptic -> equatorial
    assert np.allclose(frames.inertial_thrust_direction(d_ec, 5.5e8, "EarthMJ2000Ec"), d_eq, atol=1e-15)
    with pytest.raises(RunError) as exc:
        frames.inertial_thrust_direction(d_ec, 5.5e8, "SunEarthRot")
    assert exc.value.code == "R313"
