"""Solar radiation pressure (spherical / cannonball) and the conical shadow function.

numba leaf kernels, ``@njit(cache=True)``, plain floats and float64 arrays.

Public kernels (contract with ``missionseq.kernels.rhs``)
--------------------------------------------------------
``srp_accel(r_sun_to_sc, cr, area_m2, mass_kg, flux_W_m2, au_km, nu, out_a, out_dadr, want_partials) -> None``
    GMAT's spherical SRP model (``SolarRadiationPressure::GetDerivatives``, Montenbruck & Gill
    eq. 3.75)::

        a = nu * Cr * (Flux / c) * (A / m) * (AU / d)^2 * d_hat * 1e-3      [km/s^2]

    with ``d = r_sun_to_sc`` (km, Sun -> spacecraft), ``Flux`` in W/m^2 at 1 AU, ``c`` in m/s,
    ``A`` in m^2, ``m`` in kg (the factor 1e-3 converts m/s^2 to km/s^2).  If ``want_partials``,
    ``out_dadr`` (3, 3) receives ``d a / d r_sc`` (1/s^2) for fixed ``nu`` (the shadow
    function's own gradient is not included, as in GMAT).
``conical_shadow_fraction(r_sc, r_sun, r_occ, R_sun, R_occ) -> float``
    Fraction of the solar disk visible (1 = full sun, 0 = umbra), GMAT's ``DualCone`` model
    (``ShadowState::FindShadowState``, Montenbruck & Gill sect. 3.4.2): apparent radii
    ``a = asin(R_sun/|r_sun - r_sc|)``, ``b = asin(R_occ/|r_occ - r_sc|)``, separation ``c``;
    full sun if the spacecraft is on the sunward side of the occulting body or ``c >= a + b``;
    umbra if ``c < b - a``; annular (``1 - b^2/a^2``) if ``c < a - b``; otherwise penumbra with
    the circle-overlap area.  All positions in the same frame and origin, km.

Defaults (GMAT): ``FLUX_W_M2 = 1367``, ``SPEED_OF_LIGHT_M_S = 299792458``,
``AU_KM = 149597870.691`` (GMAT ``Nominal_Sun``), ``SUN_RADIUS_KM = 695990``.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "FLUX_W_M2",
    "SPEED_OF_LIGHT_M_S",
    "AU_KM",
    "SUN_RADIUS_KM",
    "srp_accel",
    "conical_shadow_fraction",
]

#: Solar flux at 1 AU, W/m^2 (GMAT default ``Flux``, IERS 1996).
FLUX_W_M2 = 1367.0
#: Speed of light, m/s (GMAT ``GmatPhysicalConstants::c``).
SPEED_OF_LIGHT_M_S = 299792458.0
#: Astronomical unit used to scale the flux, km (GMAT default ``Nominal_Sun``).
AU_KM = 149597870.691
#: Solar radius for the shadow cone, km (GMAT ``STAR_EQUATORIAL_RADIUS``).
SUN_RADIUS_KM = 695990.0


@njit(cache=True)
def srp_accel(r_sun_to_sc, cr, area_m2, mass_kg, flux_W_m2, au_km, nu, out_a, out_dadr, want_partials):
    """Spherical SRP acceleration, km/s^2, pointing away from the Sun.

    Parameters
    ----------
    r_sun_to_sc : float64[3]
        Spacecraft position relative to the Sun, km.
    cr : float
        Reflectivity coefficient Cr.
    area_m2 : float
        SRP area, m^2.
    mass_kg : float
        Spacecraft total mass, kg.
    flux_W_m2 : float
        Solar flux at ``au_km``, W/m^2.
    au_km : float
        Distance at which ``flux_W_m2`` applies, km.
    nu : float
        Shadow fraction in [0, 1] (1 = full sun).
    out_a : float64[3]
        Output acceleration, km/s^2.
    out_dadr : float64[3, 3]
        Output ``d a / d r_sc`` (1/s^2), written only if ``want_partials``.
    want_partials : bool
        Compute the gradient.
    """
    x = r_sun_to_sc[0]
    y = r_sun_to_sc[1]
    z = r_sun_to_sc[2]
    d2 = x * x + y * y + z * z
    d = math.sqrt(d2)
    # k * r / |r|^3 with k in km^3/s^2
    k = nu * cr * (flux_W_m2 / SPEED_OF_LIGHT_M_S) * (area_m2 / mass_kg) * 1.0e-3 * au_km * au_km
    f = k / (d2 * d)
    out_a[0] = f * x
    out_a[1] = f * y
    out_a[2] = f * z
    if want_partials:
        g = 3.0 * f / d2
        for i in range(3):
            for j in range(3):
                out_dadr[i, j] = -g * r_sun_to_sc[i] * r_sun_to_sc[j]
            out_dadr[i, i] += f


@njit(cache=True)
def conical_shadow_fraction(r_sc, r_sun, r_occ, R_sun, R_occ):
    """Visible fraction of the solar disk behind one spherical occulting body.

    Parameters
    ----------
    r_sc, r_sun, r_occ : float64[3]
        Positions of the spacecraft, the Sun and the occulting body (same frame/origin), km.
    R_sun, R_occ : float
        Radii of the Sun and the occulting body, km.

    Returns
    -------
    float
        1.0 in full sun, 0.0 in umbra (or inside the body), in between in penumbra/annular.
    """
    sx = r_sun[0] - r_sc[0]
    sy = r_sun[1] - r_sc[1]
    sz = r_sun[2] - r_sc[2]
    ox = r_occ[0] - r_sc[0]
    oy = r_occ[1] - r_sc[1]
    oz = r_occ[2] - r_sc[2]
    # sunward side of the occulting body: lit (GMAT's first test)
    ux = r_sun[0] - r_occ[0]
    uy = r_sun[1] - r_occ[1]
    uz = r_sun[2] - r_occ[2]
    if -(ox * ux + oy * uy + oz * uz) > 0.0:
        return 1.0
    ds = math.sqrt(sx * sx + sy * sy + sz * sz)
    do = math.sqrt(ox * ox + oy * oy + oz * oz)
    if do <= R_occ:
        return 0.0
    a = math.asin(min(1.0, R_sun / ds))
    b = math.asin(R_occ / do)
    cosc = (sx * ox + sy * oy + sz * oz) / (ds * do)
    c = math.acos(max(-1.0, min(1.0, cosc)))
    if c >= a + b:
        return 1.0
    if c < b - a:
        return 0.0
    if c < a - b:
        return 1.0 - (b * b) / (a * a)
    # penumbra: area of the overlap of disks of radii a, b at distance c
    xx = (c * c + a * a - b * b) / (2.0 * c)
    yy = math.sqrt(max(0.0, a * a - xx * xx))
    area = (
        a * a * math.acos(max(-1.0, min(1.0, xx / a)))
        + b * b * math.acos(max(-1.0, min(1.0, (c - xx) / b)))
        - c * yy
    )
    nu = 1.0 - area / (math.pi * a * a)
    return min(1.0, max(0.0, nu))
