"""Ephemeris providers (passed down explicitly, never global) and their Chebyshev tables.

``DE421Ephemeris()`` evaluates JPL DE421 (``de421`` package through jplephem) and re-tabulates it
exactly into :class:`ChebTable` segments evaluated by :mod:`missionseq.kernels.chebyshev`.
"""
from missionseq.ephem.constants import GMAT_AU_KM, GMAT_BODY_CONSTANTS, BodyConstants, body_constants
from missionseq.ephem.de421 import BODIES, DE421Ephemeris
from missionseq.ephem.errors import EphemerisError, EphemerisRangeError, UnknownBodyError
from missionseq.ephem.table import ChebTable, reexpansion_matrix

__all__ = [
    "BODIES", "BodyConstants", "ChebTable", "DE421Ephemeris", "EphemerisError", "EphemerisRangeError",
    "GMAT_AU_KM", "GMAT_BODY_CONSTANTS", "UnknownBodyError", "body_constants", "reexpansion_matrix",
]
