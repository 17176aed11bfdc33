"""GMAT's default body constants, as the frames package sees them.

There is ONE table in the project: :mod:`missionseq.ephem.constants` (GMAT's ``GmatDefaults.hpp``
values: GM, equatorial radius, flattening). This module re-exports it under the names the frames
package uses: ``GMAT_BODIES[name].mu`` (km^3/s^2), ``.equatorial_radius`` (km), ``.flattening``.
These GM values decide where a ``Barycenter`` (GM-weighted) or a ``LibrationPoint`` (CR3BP mass
ratio) lies.
"""
from __future__ import annotations

from missionseq.ephem.constants import GMAT_BODY_CONSTANTS as GMAT_BODIES
from missionseq.ephem.constants import BodyConstants, body_constants

__all__ = ["BodyConstants", "GMAT_BODIES", "body_constants"]
