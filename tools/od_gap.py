"""The gap between the engine's one-way Doppler covariance at the lunar CubeSat's planning epoch
(47 km / 1.3 m/s RSS, od_lunar_planning.mission) and the paper's (0.6-4.9 km / 15-47 mm/s), one
modelling choice at a time (docs/estimation.md, "Why one-way Doppler gave 47 km").

Each variant is a small script on the study's spacecraft (missions/lunar_cubesat/resources.inc):
tracking every 60 s from deployment (16 Nov 2022 12:30 UTC) to the planning epoch 14 h later,
10 deg masks; the formal covariance at the planning epoch from

- ``instantaneous``: RunCovarianceAnalysis (geometric model, the spacecraft propagated to the
  planning epoch first), or
- ``light time``: RunSimulator (noise off) + RunEstimator with a BatchEstimator at deployment
  (light-time models, oscillator), mapped to the planning epoch with EstimationEpoch.

Run:  python tools/od_gap.py        (about a minute; prints a Markdown table)
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SITES = {"Goldstone": (35.4267, 243.1100, 1.0), "Madrid": (40.4314, 355.7519, 0.83),
         "Canberra": (-35.4014, 148.9817, 0.69), "WhiteSands": (32.5007, 253.3806, 1.45),
         "Wallops": (37.9249, 284.5246, 0.0)}
DSN = ("Goldstone", "Madrid", "Canberra")
USA = ("Goldstone", "WhiteSands", "Wallops")
PLAN = "17 Nov 2022 02:30:00.000"
APRIORI = "[100 0 0 0 0 0; 0 100 0 0 0 0; 0 0 100 0 0 0; 0 0 0 1e-6 0 0; 0 0 0 0 1e-6 0; 0 0 0 0 0 1e-6]"


def script(model: str, stations, bias: str, step: float = 60.0, apriori: bool = False, sigma: float = 15e-6,
           final: str = PLAN) -> str:
    """``bias``: 'station' (one per station, no a priori), 'oscillator' (one, no a priori),
    'oscillator 1 m/s' (one, a priori 1 m/s), 'none' (known)."""
    em = [f"Create ErrorModel Dop;", "Dop.Type = 'RangeRate';", f"Dop.NoiseSigma = {sigma!r};"]
    if bias == "station":
        em.append("Dop.SolveFors = {Bias};")
    elif bias.startswith("oscillator"):
        em.append("Dop.SolveFors = {OscillatorBias};")
        if "1 m/s" in bias:
            em.append("Dop.OscillatorBiasSigma = 1e-3;")
    lines = ["#Include 'resources.inc'", "Sat.Id = 'LunarCubeSat';", *em]
    lines.append("Create GroundStation " + " ".join(stations) + ";")
    for s in stations:
        lat, lon, alt = SITES[s]
        lines += [f"{s}.StateType = Spherical;", f"{s}.HorizonReference = Ellipsoid;", f"{s}.Location1 = {lat};",
                  f"{s}.Location2 = {lon};", f"{s}.Location3 = {alt};", f"{s}.MinimumElevationAngle = 10;",
                  f"{s}.Id = '{s}';", f"{s}.ErrorModels = {{Dop}};"]
    lines.append("Create TrackingFileSet Data Truth;")
    for s in stations:
        lines += [f"Data.AddTrackingConfig = {{{{Est, {s}}}, 'RangeRate'}};",
                  f"Truth.AddTrackingConfig = {{{{Sat, {s}}}, 'RangeRate'}};"]
    lines += ["Data.FileName = {'gap.gmd'};", "Truth.FileName = {'gap.gmd'};",
              "Create Spacecraft Est;", "Est.DateFormat = UTCGregorian;", "Est.Epoch = '16 Nov 2022 12:30:00.000';",
              "Est.X = -57700;", "Est.Y = 7165;", "Est.Z = -24548;", "Est.VX = -3.029;", "Est.VY = -0.729;",
              "Est.VZ = -0.904;", "Est.DryMass = 13;", "Est.Id = 'LunarCubeSat';", f"Est.OrbitErrorCovariance = {APRIORI};"]
    span = [f"EpochFormat = UTCGregorian;", "InitialEpoch = '16 Nov 2022 12:30:00.000';", f"FinalEpoch = '{final}';",
            f"MeasurementTimeStep = {step!r};", "Propagator = Prop;"]
    if model == "instantaneous":
        lines += ["Create BatchEstimator BLS;", "BLS.Measurements = {Data};"] + [f"BLS.{x}" for x in span]
        if apriori:
            lines.append("BLS.UseInitialCovariance = true;")
        lines += ["BeginMissionSequence;", "Propagate Prop(Est) {Est.ElapsedSecs = 50400};", "RunCovarianceAnalysis BLS;"]
    else:
        lines += ["Create Simulator Sim;", "Sim.AddData = {Truth};", "Sim.AddNoise = Off;"] + [f"Sim.{x}" for x in span]
        lines += ["Create BatchEstimator BLS;", "BLS.Measurements = {Data};", "BLS.Propagator = Prop;",
                  "BLS.EstimationEpochFormat = UTCGregorian;", f"BLS.EstimationEpoch = '{PLAN}';"]
        if apriori:
            lines.append("BLS.UseInitialCovariance = true;")
        lines += ["BeginMissionSequence;", "RunSimulator Sim;", "RunEstimator BLS;"]
    return "\n".join(lines) + "\n"


VARIANTS = [
    ("today: DSN, instantaneous, a bias per station, no a priori", dict(model="instantaneous", stations=DSN,
                                                                           bias="station")),
    # Madrid never sees the spacecraft: its bias is not estimated (W609), as in the first row
    ("+ light time (downlink)", dict(model="light time", stations=DSN, bias="station")),
    ("+ one oscillator bias for all stations (no a priori)", dict(model="light time", stations=DSN, bias="oscillator")),
    ("+ oscillator bias a priori 1 m/s", dict(model="light time", stations=DSN, bias="oscillator 1 m/s")),
    ("bias known (none estimated)", dict(model="light time", stations=DSN, bias="none")),
    ("oscillator 1 m/s + state a priori 10 km / 1 m/s", dict(model="light time", stations=DSN,
                                                             bias="oscillator 1 m/s", apriori=True)),
    ("USA stations, oscillator 1 m/s + a priori (od_trade's backup)", dict(model="light time", stations=USA,
                                                                           bias="oscillator 1 m/s", apriori=True)),
    ("DSN, oscillator 1 m/s, one point every 6 s", dict(model="light time", stations=DSN, bias="oscillator 1 m/s",
                                                        step=6.0)),
    ("DSN, oscillator 1 m/s, 1.5 mm/s noise", dict(model="light time", stations=DSN, bias="oscillator 1 m/s",
                                                   sigma=1.5e-6)),
]


def main() -> None:
    from missionseq.interp.run import run_checked
    from missionseq.lang.checker import check
    from missionseq.lang.parser import parse_text

    print("| variant | measurements | 1-σ position x, y, z (km) | RSS km | 1-σ velocity x, y, z (mm/s) | RSS mm/s |")
    print("| --- | --- | --- | --- | --- | --- |")
    base = ROOT / "missions" / "lunar_cubesat" / "gap.mission"  # the includes resolve from here
    for label, kw in VARIANTS:
        text = script(**kw)
        with tempfile.TemporaryDirectory() as out:
            res = run_checked(check(parse_text(text, str(base))), Path(out), quiet=True)
        e = [x for x in res["estimation"] if "covariance" in x][-1]
        P = np.array(e["covariance"])
        s = np.sqrt(np.diag(P))
        print(f"| {label} | {e['total_measurements']} | {s[0]:.3g}, {s[1]:.3g}, {s[2]:.3g} | "
              f"{np.sqrt(np.sum(s[:3] ** 2)):.3g} | {s[3] * 1e6:.3g}, {s[4] * 1e6:.3g}, {s[5] * 1e6:.3g} | "
              f"{np.sqrt(np.sum(s[3:] ** 2)) * 1e6:.3g} |", flush=True)


if __name__ == "__main__":
    main()
