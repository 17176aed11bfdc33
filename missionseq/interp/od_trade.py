"""The OD-strategy trade of a run: each estimate named by its estimator's ``Strategy``, with the
``Analyze`` block that sampled its covariance, becomes one row of ``run.json``'s
``od.strategies`` (and of ``od_strategies.txt`` and ``od_strategies.png``):

- ``name``; ``position_sigma_km`` (3) and ``velocity_sigma_mmps`` (3): the 1-σ of the covariance
  the Analyze block used (EarthMJ2000Eq axes) and its epoch;
- ``consistent``: the estimator's OD Monte Carlo passed its NEES test (``None``: no Monte Carlo);
- ``dv_sigma_mps``: per burn ``|δΔV|`` and ``dv_budget_99_mps`` (:mod:`missionseq.od.budget`),
  from the block's first ``UnscentedTransform`` (else its first method).
"""
from __future__ import annotations

import numpy as np

__all__ = ["od_strategies"]


def _rows(ctx) -> list[dict]:
    from missionseq.od.budget import dv_dispersion

    rows: dict[str, dict] = {}
    for e in ctx.estimation_results:
        name = e.get("strategy")
        if not name:
            continue
        c = e.get("consistency")
        rows[name] = {"name": name, "estimator": e["estimator"], "label": e["label"], "epoch_utc": e["epoch_utc"],
                      "consistent": None if c is None else bool(c["consistent"]),
                      "nees_fraction_inside": None if c is None else c["fraction_inside"],
                      "measurements": e["total_measurements"]}
    blocks: dict[str, list[dict]] = {}
    for a in ctx.analysis_results:
        name = a["input"].get("strategy")
        if name in rows:
            blocks.setdefault(name, []).append(a)
    out = []
    for name, row in rows.items():
        entries = blocks.get(name)
        if not entries:
            continue
        a = next((x for x in entries if x["method"] == "UT"), entries[0])
        P = np.array(a["input"]["cov"])
        sig = np.sqrt(np.diag(P))
        dv_sigma, budget = dv_dispersion(a["outputs"], np.array(a["cov"]))
        row.update({"analysis": a["label"], "method": a["resource"], "planning_epoch_utc": a["input"]["epoch_utc"],
                    "position_sigma_km": sig[:3].tolist(), "velocity_sigma_mmps": (sig[3:] * 1e6).tolist(),
                    "dv_sigma_mps": dv_sigma, "dv_budget_99_mps": budget,
                    "replans_failed": int(a["failed"])})
        out.append(row)
    return out


def _table(rows: list[dict]) -> str:
    burns = list(dict.fromkeys(b for r in rows for b in r["dv_sigma_mps"]))
    head = (f"{'strategy':<34}{'sigma pos x,y,z km':>26}{'sigma vel x,y,z mm/s':>26}{'NEES ok':>9}"
            + "".join(f"{'|dDV| ' + b:>14}" for b in burns) + f"{'99% budget':>12}")
    lines = ["OD strategies at the planning epoch: covariance, consistency, dV dispersion (m/s) and the 99 % budget "
             "of sum |dDV|", head]
    for r in rows:
        p = " ".join(f"{x:7.3g}" for x in r["position_sigma_km"])
        v = " ".join(f"{x:7.3g}" for x in r["velocity_sigma_mmps"])
        ok = "-" if r["consistent"] is None else ("yes" if r["consistent"] else "NO")
        lines.append(f"{r['name']:<34}{p:>26}{v:>26}{ok:>9}"
                     + "".join(f"{r['dv_sigma_mps'].get(b, float('nan')):14.4g}" for b in burns)
                     + f"{r['dv_budget_99_mps']:12.4g}")
    return "\n".join(lines) + "\n"


def od_strategies(ctx) -> list[dict] | None:
    """The rows (None when no estimator names a Strategy); writes the table and the plot."""
    from missionseq.io.paths import safe_output_path
    from missionseq.od.plots import draw_budget

    if not any(e.get("strategy") for e in ctx.estimation_results):
        return None
    rows = _rows(ctx)
    if not rows:
        return []
    txt, _ = safe_output_path(ctx.out_dir, "od_strategies.txt")
    txt.write_text(_table(rows), encoding="utf-8")
    png, _ = safe_output_path(ctx.out_dir, "od_strategies.png")
    burns = list(dict.fromkeys(b for r in rows for b in r["dv_sigma_mps"]))
    draw_budget(png, [r["name"] for r in rows], [r["dv_budget_99_mps"] for r in rows],
                "99 % dV budget of the re-planned burns against OD strategy",
                {b: [r["dv_sigma_mps"].get(b, 0.0) for r in rows] for b in burns})
    for p in (txt, png):
        if p.as_posix() not in ctx.outputs:
            ctx.outputs.append(p.as_posix())
    if not ctx.quiet:
        print(_table(rows), flush=True)
    return rows
