"""The kinematic model in a cylindrical silo: the field on rings, its exact solutions, the rate.

In a cylinder of radius R with a circular outlet of radius ``R_0`` on the
axis, the kinematic model (Nedderman and Tüzün, Powder Technol. 22, 243
(1979)) reads, with ``v >= 0`` the downward speed and z up from the floor
(docs/model.md, section 5.4):

    dv/dz = B (1/r) d/dr (r dv/dr),        u_r = +B dv/dr

(continuity ``(1/r) d(r u_r)/dr = dv/dz``).  The wall carries no flux
(``dv/dr = 0`` at R), the axis none by symmetry.  Discretised
(:func:`cylindrical_field`) as ``TransientTerm() == DiffusionTerm(coeff=B)``
on a FiPy ``CylindricalGrid1D`` of the deposit's rings (FiPy weighs the
cells by their radius and the faces by theirs, so implicit Euler keeps
``sum_i v_i r_i`` - the rate - exactly in exact arithmetic), marched up
the deposit's horizontal faces; the floor is the outlet's top hat (the
volume rate over the outlet's area, each floor face weighed by its overlap
with the outlet's disc).  Volume fluxes: ``W = v A_i`` through the rings'
horizontal faces (``A_i = pi (r_{i+1}^2 - r_i^2)``), made to carry Q exactly
through every section, and the radial ``U`` from continuity ring by ring
from the axis (:func:`~.kinematic.conservative_fluxes`).

Exact solutions: a point outlet in an unbounded bed,
``v = Q / (4 pi B z) exp(-r^2 / (4 B z))`` (:func:`point_outlet_solution_3d`);
between the walls, the Bessel series (:func:`bessel_series_solution`).

The rate of a circular orifice (:func:`beverloo_rate_3d`): Beverloo,
Leniger and van de Velde, Chem. Eng. Sci. 15, 260 (1961),
``W = C rho_b sqrt(g) (D - k d)^{5/2}``, so the bulk volume rate is
``Q = C sqrt(g) (D - k d)^{5/2}`` with ``D = 2 R_0``.
"""

import math

import numpy as np

from ...errors import ParameterError, check_positive, quote
from .kinematic import ImplicitMarch, KinematicField, conservative_fluxes

__all__ = ["BEVERLOO_C_3D", "ring_areas", "outlet_fluxes_3d", "cylindrical_field",
           "point_outlet_solution_3d", "bessel_series_solution", "beverloo_rate_3d"]

#: Beverloo's C of a circular orifice, bulk volume rate Q = C sqrt(g) (D - k d)^{5/2}:
#: 0.58 as commonly quoted from Beverloo et al. (1961) (recalled, not read off a stored copy:
#: calibrate it; docs/model.md, section 5.4)
BEVERLOO_C_3D = 0.58


def ring_areas(nr, dr):
    """The horizontal area of each ring, ``pi (r_{i+1}^2 - r_i^2) = 2 pi r_i dr`` (centres)."""
    edges = np.arange(nr + 1) * dr
    return np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)


def outlet_fluxes_3d(nr, dr, radius, rate):
    """The volume flux through each ring of the floor: the rate over the outlet's disc
    (``Q / (pi R_0^2)``) times the ring's overlap with it; they sum to Q to round-off."""
    edges = np.arange(nr + 1) * dr
    inner, outer = edges[:-1], np.minimum(edges[1:], radius)
    overlap = np.pi * np.clip(outer ** 2 - inner ** 2, 0.0, None)
    return rate / (np.pi * radius ** 2) * overlap


def cylindrical_field(nr, dr, ny, dy, b, radius, rate):
    """The kinematic model's velocity on an (ny, nr) grid of rings, solved with FiPy.

    ``dv/dz = B (1/r) d/dr (r dv/dr)`` as ``TransientTerm() ==
    DiffusionTerm(coeff=B)`` on a ``CylindricalGrid1D`` (the axis and the
    wall closed), one implicit step ``dy`` per horizontal face of the
    deposit, from the floor's top hat (:func:`outlet_fluxes_3d` over the
    rings' areas); FiPy's matrix built and factorised once
    (:class:`~.kinematic.ImplicitMarch`).  Returns a :class:`~.kinematic.KinematicField` whose
    ``W`` (downward, through the rings' horizontal faces) and ``U`` (radial,
    outwards, through the cylindrical faces) are volume fluxes, divergence
    free to round-off; ``dx`` is dr.
    """
    from fipy import CylindricalGrid1D
    b = check_positive("kinematic_b", b)
    areas = ring_areas(nr, dr)
    W0 = outlet_fluxes_3d(nr, dr, radius, rate)
    march = ImplicitMarch(CylindricalGrid1D(nr=nr, dr=dr), b, dy)
    v_faces = np.empty((ny + 1, nr))
    v_faces[0] = W0 / areas
    for j in range(1, ny + 1):
        v_faces[j] = march.step(v_faces[j - 1])
    W, U = conservative_fluxes(v_faces, areas, W0)
    field = KinematicField(v_faces, W, U, rate, b, 2 * radius, 0.0, dr, dy)
    # the radial speed at the cell centres: the flux over the cylindrical faces' area
    edges = np.arange(nr + 1) * dr
    face_area = 2 * np.pi * edges * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        ur = np.where(face_area > 0, U / np.where(face_area > 0, face_area, 1.0), 0.0)
    field.u = 0.5 * (ur[:, 1:] + ur[:, :-1])
    field.areas = areas
    return field


def point_outlet_solution_3d(r, z, rate, b):
    """The exact field of a point outlet in an unbounded bed (the 2-D heat kernel):
    ``v = Q / (4 pi B z) exp(-r^2 / (4 B z))``."""
    z = np.asarray(z, dtype=float)
    return rate / (4 * np.pi * b * z) * np.exp(-np.asarray(r) ** 2 / (4 * b * z))


def bessel_series_solution(r, z, wall, radius, rate, b, modes=2000):
    """The exact field of an outlet of radius ``R_0`` on the axis of a cylinder of radius R.

    With ``dv/dr = 0`` at the wall the eigenfunctions are ``J_0(k_n r)``,
    ``J_1(k_n R) = 0``; the floor's top hat has the coefficients
    ``a_n = (Q / (pi R_0^2)) (R_0 J_1(k_n R_0) / k_n) / (R^2 J_0(k_n R)^2 / 2)``
    (``a_0 = Q / (pi R^2)``), each decaying as ``exp(-B k_n^2 z)``.
    """
    from scipy.special import j0, j1, jn_zeros
    r = np.asarray(r, dtype=float)
    k = jn_zeros(1, modes) / wall
    a = (rate / (np.pi * radius ** 2) * radius * j1(k * radius) / k
         / (0.5 * wall ** 2 * j0(k * wall) ** 2))
    decay = np.exp(-b * k ** 2 * float(z))
    return rate / (np.pi * wall ** 2) + j0(np.multiply.outer(r, k)) @ (a * decay)


def beverloo_rate_3d(radius, grain_size, c=BEVERLOO_C_3D, k=1.4, gravity=1.0):
    """The bulk volume rate of a circular orifice of radius ``R_0``:
    ``Q = C sqrt(g) (2 R_0 - k d)^{5/2}`` (Beverloo et al. 1961).  ParameterError when
    ``2 R_0 <= k d`` (the outlet jams)."""
    radius, d = check_positive("outlet_radius", radius), check_positive("grain_size", grain_size)
    c, g = check_positive("beverloo_c", c), check_positive("gravity", gravity)
    if not 2 * radius > k * d:
        raise ParameterError(f"outlet_radius = {quote(radius)}: the diameter must exceed "
                             f"k d = {k * d:g} (Beverloo's law gives no flow below it)")
    return c * math.sqrt(g) * (2 * radius - k * d) ** 2.5
