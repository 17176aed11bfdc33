"""``RunCovarianceAnalysis Est``: the formal orbit-determination covariance of simulated tracking.

Semantics (docs/estimation.md):

1. The estimation epoch is the spacecraft's epoch when the command runs (GMAT's
   ``EstimationEpoch = FromParticipants``); the spacecraft is the one of the estimator's tracking
   strands.
2. Its trajectory is propagated with the estimator's ``Propagator``, without thrust, from that
   epoch to every epoch ``InitialEpoch + k MeasurementTimeStep`` up to ``FinalEpoch`` (before
   and/or after it), with the STM.
3. At every such epoch each station above its ``MinimumElevationAngle`` takes one measurement of
   each of its types (noise free: only the geometry and the noise σ matter).
4. ``Λ = P̄⁻¹ + Σ Hᵢᵀ Wᵢ Hᵢ``, ``P = Λ⁻¹``; the 6x6 state block (biases, if solved for, are
   estimated with it) becomes the spacecraft's ``OrbitErrorCovariance``, which a following
   ``Analyze`` block samples.
5. The result goes to ``run.json`` (``estimation``), to the estimator's ``ReportFile`` and to the
   terminal.
"""
from __future__ import annotations

import sys

import numpy as np

from missionseq.lang import ast as A
from missionseq.lang.diagnostics import RunError
from missionseq.lang.estimation_check import tracking_strands

#: frame of the covariance (the internal frame)
FRAME = "EarthMJ2000Eq"
#: more measurement epochs than this is refused (a mistyped step or span)
MAX_EPOCHS = 2_000_000


def _epoch(ex, est: str, field: str) -> float:
    from missionseq.time import to_tdb

    v = ex.res.values[est]
    fmt = str(v["EpochFormat"])
    value = v[field]
    try:
        return float(to_tdb(value if isinstance(value, str) and fmt.endswith("Gregorian") else float(value), fmt))
    except (ValueError, TypeError, RunError) as exc:
        raise RunError("R701", f"{est}.{field} = {value!r} is not an epoch in {fmt}: {exc}",
                       ex.res.span(est, field)) from exc


def _station(ex, name: str):
    from missionseq.od import station_from_location

    v = ex.res.values[name]
    assigned = ex.res.spans.get(name, {})
    loc = [float(v[f"Location{i}"]) for i in (1, 2, 3)]
    for i, alias in enumerate(("Latitude", "Longitude", "Altitude")):
        if alias in assigned:
            loc[i] = float(v[alias])
    earth = ex.frames.constants["Earth"]
    return station_from_location(name, str(v["StateType"]), str(v["HorizonReference"]), loc, earth["radius"],
                                 earth["flattening"], float(v["MinimumElevationAngle"]))


def _error_models(ex, station: str) -> dict[str, str]:
    res = ex.res
    return {str(res.values[m]["Type"]): m for m in (res.values[station].get("ErrorModels") or ())}


def _strands(ex, est: str):
    """Strands (one per station and one-/two-way), the spacecraft name, and a description."""
    from missionseq.od import Strand

    res = ex.res
    grouped: dict[tuple[str, str], list[str]] = {}
    sc_name = None
    for fs in res.values[est].get("Measurements") or ():
        for names, types, _span in tracking_strands(res.checked.assignments.get(fs, [])):
            sc_name = next(n for n in names if res.type_of(n) == "Spacecraft")
            station = next(n for n in names if res.type_of(n) == "GroundStation")
            way = "two-way" if len(names) == 3 else "one-way"
            kinds = grouped.setdefault((station, way), [])
            kinds.extend(t for t in types if t not in kinds)
    strands, info = [], []
    for (station, way), kinds in grouped.items():
        st = _station(ex, station)
        models = _error_models(ex, station)
        em = [res.values[models[k]] for k in kinds]
        strands.append(Strand(st, tuple(kinds), tuple(float(m["NoiseSigma"]) for m in em),
                              bias=tuple(float(m["Bias"]) for m in em),
                              solve_bias=tuple("Bias" in (m.get("SolveFors") or ()) for m in em),
                              bias_sigma=tuple(float(m["BiasSigma"]) if float(m["BiasSigma"]) < 1e69 else np.inf
                                               for m in em)))
        info.append({"station": station, "way": way, "error_models": {k: models[k] for k in kinds}})
    return strands, sc_name, info


def _apriori(ex, est: str, sc, span):
    if not ex.res.values[est]["UseInitialCovariance"]:
        return None, "none"
    from missionseq.covariance import CovarianceError, validate_covariance

    if sc.covariance is None:
        raise RunError("R701", f"{est}.UseInitialCovariance is true but {sc.name} has no OrbitErrorCovariance",
                       span)
    try:
        P0 = validate_covariance(sc.covariance, f"{sc.name}.OrbitErrorCovariance", size=6)
    except CovarianceError as exc:
        raise RunError("R701", str(exc), span) from exc
    if np.linalg.eigvalsh(P0)[0] <= 0.0:
        raise RunError("R701", f"{sc.name}.OrbitErrorCovariance is singular: it cannot be the a priori of "
                               f"{est} (UseInitialCovariance)", span)
    return P0, f"{sc.name}.OrbitErrorCovariance"


def run_covariance_analysis(ex, s: A.RunCovarianceAnalysis) -> None:
    from missionseq.od import (TrackingGeometry, apriori_information, design, formal_covariance,
                               information_matrix, sample_times, schedule, stm_trajectory)

    est = s.estimator
    v = ex.res.values[est]
    strands, sc_name, info = _strands(ex, est)
    sc = ex.world.spacecraft[sc_name]
    if sc.active_burns:
        raise RunError("R701", f"{sc_name} has finite burns firing ({', '.join(sc.active_burns)}): the tracking arc "
                               "is propagated without thrust; end the burns before RunCovarianceAnalysis", s.span)
    t_start, t_end = _epoch(ex, est, "InitialEpoch"), _epoch(ex, est, "FinalEpoch")
    if t_end < t_start:
        raise RunError("R701", f"{est}.FinalEpoch is before its InitialEpoch", ex.res.span(est, "FinalEpoch"))
    step = float(v["MeasurementTimeStep"])
    if (t_end - t_start) / step + 1 > MAX_EPOCHS:
        raise RunError("R701", f"{est}: {(t_end - t_start) / step + 1:.3g} measurement epochs (span / "
                               f"MeasurementTimeStep) is more than {MAX_EPOCHS:,}; use a longer step",
                       ex.res.span(est, "MeasurementTimeStep"))
    times = sample_times(t_start, t_end, step)
    t0 = float(sc.epoch)
    prop_name = str(v["Propagator"])
    prop = ex.propagation.propagator(prop_name, min(t0, times[0]), max(t0, times[-1]))
    central = ex.propagation.setup(prop_name).central
    x0 = ex.frames.relative_to_body(np.asarray(sc.rv)[None, :], np.array([t0]), central)[0]
    srp = (sc.cr, sc.srp_area) if prop.spec.force_model.srp is not None else None
    states_c, stm = stm_trajectory(prop, t0, x0, times, mass=sc.total_mass, srp=srp)
    states = ex.propagation._from_central(states_c, times, central)  # Earth-centred, as the stations
    geometry = TrackingGeometry.build(strands, times)
    obs = schedule(geometry, states)
    if len(obs) == 0:
        raise RunError("R702", f"{est}: no measurements: {sc_name} is never above the elevation mask of "
                               f"{', '.join(st.station.name for st in strands)} between {_utc(times[0])} and "
                               f"{_utc(times[-1])} UTC", s.span)
    P0, apriori = _apriori(ex, est, sc, s.span)
    geometry = geometry.observed(obs)  # no bias for a type a station never measured
    _, H = design(geometry, obs, states, stm)
    lam = information_matrix(H, obs.sigma, apriori_information(geometry, P0))
    P = formal_covariance(lam, geometry.parameter_names())
    sc.covariance = P[:6, :6].copy()
    sc.covariance_epoch = t0
    if ex.ctx.silent:
        return  # inside a solver's iterations: the converged pass records it
    entry = _entry(s, est, sc_name, t0, times, geometry, obs, info, apriori, P)
    ex.ctx.estimation_results.append(entry)
    text = report_text(entry)
    _write_report(ex, est, text)
    if not ex.ctx.quiet:
        print(text, file=sys.stdout, flush=True)


def _utc(t: float) -> str:
    from missionseq.time import TimeError, utc_iso

    try:
        return utc_iso(float(t))
    except TimeError:
        return f"TDB {float(t):.3f} s"


def _entry(s, est, sc_name, t0, times, geometry, obs, info, apriori, P) -> dict:
    from missionseq.od import UNITS

    counts = obs.counts(geometry)
    stations = []
    for i, (strand, meta) in enumerate(zip(geometry.strands, info)):
        st = strand.station
        mine = {k: int(np.count_nonzero((obs.strand == i) & (obs.kind == j))) for j, k in enumerate(strand.kinds)}
        stations.append({
            "name": st.name, "way": meta["way"], "location_body_fixed_km": st.r_bf.tolist(),
            "min_elevation_deg": st.min_elevation_deg,
            "passes": [{"start_utc": _utc(a), "end_utc": _utc(b), "epochs": n} for a, b, n in obs.passes[i]],
            "measurements": mine,
            "noise_sigma": {k: {"value": sg, "unit": UNITS[k]} for k, sg in zip(strand.kinds, strand.sigma)},
            "error_models": meta["error_models"],
        })
    per_type: dict[str, int] = {}
    for row in counts.values():
        for k, n in row.items():
            per_type[k] = per_type.get(k, 0) + n
    biases = [{"station": geometry.strands[i].station.name, "type": geometry.strands[i].kinds[j],
               "sigma": float(np.sqrt(P[6 + n, 6 + n])), "unit": UNITS[geometry.strands[i].kinds[j]]}
              for n, (i, j) in enumerate(geometry.bias_columns())]
    Pxx = P[:6, :6]
    sig = np.sqrt(np.diag(Pxx))
    return {
        "label": s.label or f"RunCovarianceAnalysis@{s.span.line}", "estimator": est, "spacecraft": sc_name,
        "epoch_utc": _utc(t0), "epoch_tdb_seconds_past_j2000": t0, "frame": FRAME,
        "span": {"start_utc": _utc(times[0]), "end_utc": _utc(times[-1]), "step_s": float(times[1] - times[0])
                 if len(times) > 1 else 0.0, "epochs": int(len(times))},
        "apriori": apriori, "stations": stations, "measurements": per_type, "total_measurements": int(len(obs)),
        "solved_biases": biases, "covariance": Pxx.tolist(), "sigma_position_km": sig[:3].tolist(),
        "sigma_velocity_km_s": sig[3:].tolist(), "rss_position_km": float(np.sqrt(np.trace(Pxx[:3, :3]))),
        "rss_velocity_km_s": float(np.sqrt(np.trace(Pxx[3:, 3:]))),
        "correlation": (Pxx / np.outer(sig, sig)).tolist(),
        "parameter_covariance": P.tolist(),
    }


def report_text(e: dict) -> str:
    """The estimation report (also printed to the terminal)."""
    lines = [f"RunCovarianceAnalysis {e['label']} ({e['estimator']}): formal covariance of {e['spacecraft']} at "
             f"{e['epoch_utc']} UTC",
             f"  tracking {e['span']['start_utc']} to {e['span']['end_utc']} UTC every {e['span']['step_s']:g} s; "
             f"a priori: {e['apriori']}",
             f"  measurements: {e['total_measurements']} ("
             + ", ".join(f"{k} {n}" for k, n in e["measurements"].items()) + ")"]
    for st in e["stations"]:
        sig = ", ".join(f"{k} σ {d['value']:g} {d['unit']}" for k, d in st["noise_sigma"].items())
        cnt = ", ".join(f"{k} {n}" for k, n in st["measurements"].items())
        lines.append(f"  {st['name']} ({st['way']}, mask {st['min_elevation_deg']:g} deg): {len(st['passes'])} passes; "
                     f"{cnt}; {sig}")
    for b in e["solved_biases"]:
        lines.append(f"  solved-for bias {b['station']} {b['type']}: 1-σ {b['sigma']:.6g} {b['unit']}")
    lines.append(f"  covariance ({e['frame']}, km, km/s):")
    for row in e["covariance"]:
        lines.append("    " + " ".join(f"{x:14.6e}" for x in row))
    sp, sv = e["sigma_position_km"], e["sigma_velocity_km_s"]
    lines.append(f"  1-σ position [{sp[0]:.6g} {sp[1]:.6g} {sp[2]:.6g}] km (RSS {e['rss_position_km']:.6g} km); "
                 f"velocity [{sv[0] * 1e6:.6g} {sv[1] * 1e6:.6g} {sv[2] * 1e6:.6g}] mm/s "
                 f"(RSS {e['rss_velocity_km_s'] * 1e6:.6g} mm/s)")
    lines.append(f"  stored in {e['spacecraft']}.OrbitErrorCovariance")
    return "\n".join(lines) + "\n"


def _write_report(ex, est: str, text: str) -> None:
    from missionseq.io.paths import safe_output_path

    name = str(ex.res.values[est].get("ReportFile") or f"{est}.txt")
    try:
        path, warning = safe_output_path(ex.ctx.out_dir, name)
    except ValueError as exc:
        raise RunError("R701", f"{est}.ReportFile: {exc}", ex.res.span(est, "ReportFile")) from exc
    if warning:
        ex.ctx.warnings.append(f"{ex.res.span(est, 'ReportFile')}: warning[W205]: {warning}")
    first = path.as_posix() not in ex.ctx.outputs
    with open(path, "w" if first else "a", encoding="utf-8") as fh:
        fh.write(text)
    if first:
        ex.ctx.outputs.append(path.as_posix())
