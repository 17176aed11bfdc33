"""Generate the project's gravity tables from the ``.cof`` files distributed with NASA GMAT.

Usage::

    python tools/make_gravity_tables.py [--src ../shared/data/gravity] [--degree 30]

Writes ``missionseq/data/gravity/{JGM2,JGM3,EGM96low,LP165P}.txt`` (truncated to
``--degree`` x ``--degree``, default 30).  Only this developer tool reads the GMAT files; the
package reads its own tables.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from missionseq.dynamics.gravity_field import TABLE_DEGREE, read_cof, write_table

ROOT = Path(__file__).resolve().parents[1]

#: output file -> (GMAT file, model name, frame note)
MODELS = {
    "JGM2.txt": ("JGM2.cof", "JGM-2", "Earth body-fixed (ITRF-like) axes; GMAT's default Earth field"),
    "JGM3.txt": ("JGM3.cof", "JGM-3", "Earth body-fixed (ITRF-like) axes"),
    "EGM96low.txt": ("EGM96low.cof", "EGM-96", "Earth body-fixed (ITRF-like) axes"),
    "LP165P.txt": ("LP165P.cof", "LP165P", "Moon principal-axis (PA) frame"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--src", default=str(ROOT.parent / "shared" / "data" / "gravity"))
    parser.add_argument("--degree", type=int, default=TABLE_DEGREE)
    parser.add_argument("--out", default=str(ROOT / "missionseq" / "data" / "gravity"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for fname, (cof, model, frame) in MODELS.items():
        raw = read_cof(Path(args.src) / cof)
        deg = min(args.degree, raw.degree)
        order = min(args.degree, raw.order)
        write_table(
            out / fname,
            model=model,
            source=f"as distributed with NASA GMAT, file {cof} ({raw.title}), "
            f"full field {raw.degree}x{raw.order}",
            mu=raw.mu,
            radius=raw.radius,
            C=raw.C,
            S=raw.S,
            degree=deg,
            order=order,
            notes=(
                f"truncated to degree {deg}, order {order} by tools/make_gravity_tables.py",
                f"frame: {frame}",
                f"GMAT POTFIELD normalization flag {raw.normalization_flag:g}; "
                "RECOEF values copied unchanged (GMAT reads them as normalized)",
                "mu and radius converted from m^3/s^2 and m to km^3/s^2 and km",
            ),
        )
        print(f"{out / fname}: {model} {deg}x{order} mu={raw.mu!r} R={raw.radius!r}")


if __name__ == "__main__":
    main()
