"""missionseq.frames: orbital elements, coordinate systems, calculated points, body orientation.

See docs/frames.md for every frame, point type, field and convention.
"""
from missionseq.frames.bodies import GMAT_BODIES, BodyConstants, body_constants
from missionseq.frames.coordinates import (
    BarycenterSpec,
    CoordinateSystemSpec,
    EphemerisProvider,
    FrameContext,
    LibrationPointSpec,
    SpacecraftPointSpec,
    axes_rotation,
    default_coordinate_systems,
    point_state,
    transform,
)
from missionseq.frames.elements import (
    ORBIT_PARAMETERS,
    KeplerianElements,
    ParameterInfo,
    cartesian_to_keplerian,
    keplerian_to_cartesian,
    orbit_parameter,
)
from missionseq.frames.errors import ElementsError, FrameError
from missionseq.frames.orientation import earth_fixed_rotation, moon_fixed_rotation

__all__ = [
    "GMAT_BODIES", "BodyConstants", "body_constants", "BarycenterSpec", "CoordinateSystemSpec",
    "EphemerisProvider", "FrameContext", "LibrationPointSpec", "SpacecraftPointSpec", "axes_rotation",
    "default_coordinate_systems", "point_state", "transform", "ORBIT_PARAMETERS", "KeplerianElements",
    "ParameterInfo", "cartesian_to_keplerian", "keplerian_to_cartesian", "orbit_parameter",
    "ElementsError", "FrameError", "earth_fixed_rotation", "moon_fixed_rotation",
]
