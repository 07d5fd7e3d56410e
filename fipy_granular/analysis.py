"""Reading a finished deposit: layers, the segregation front, simple metrics."""

import math

import numpy as np

from .mixture import ParameterError

__all__ = ["layers", "segregation_front", "vertical_profile", "horizontal_profile"]


def _column_index(deposit, x):
    if not 0.0 <= x <= deposit.length:
        raise ParameterError(f"x = {x!r}: must lie in [0, {deposit.length:g}]")
    return min(int(x / deposit.dx), deposit.nx - 1)


def vertical_profile(deposit, x, fields=None):
    """``(y, phi1)`` of the occupied cells on the vertical line at ``x``."""
    f = deposit.fields() if fields is None else fields
    i = _column_index(deposit, x)
    occupied = np.nan_to_num(f["fill"][:, i]) > 0.5
    return deposit.y[occupied], f["phi1"][occupied, i]


def horizontal_profile(deposit, y, fields=None):
    """``(x, phi1)`` of the occupied cells on the horizontal line at height ``y``."""
    f = deposit.fields() if fields is None else fields
    if not 0.0 <= y <= deposit.height:
        raise ParameterError(f"y = {y!r}: must lie in [0, {deposit.height:g}]")
    j = min(int(y / deposit.dy), deposit.ny - 1)
    occupied = np.nan_to_num(f["fill"][j]) > 0.5
    return deposit.x[occupied], f["phi1"][j, occupied]


def _turning_points(values, min_swing):
    """Indices and kinds (+1 max, -1 min) of extremes that stand out by ``min_swing``."""
    out = []
    if values.size == 0:
        return out
    lo_i = hi_i = 0
    direction = 0
    for k in range(1, values.size):
        v = values[k]
        if direction >= 0:
            if v > values[hi_i]:
                hi_i = k
            elif values[hi_i] - v >= min_swing:
                out.append((hi_i, 1))
                direction, lo_i = -1, k
                continue
        if direction <= 0:
            if v < values[lo_i]:
                lo_i = k
            elif v - values[lo_i] >= min_swing:
                out.append((lo_i, -1))
                direction, hi_i = 1, k
    return out


def layers(deposit, x, min_swing=0.1, y_range=None):
    """Layer pairs met going up the vertical line at ``x``.

    A layer pair is one maximum of phi_1 between two minima, where each
    extreme stands out from the previous one by at least ``min_swing``.

    Parameters
    ----------
    deposit : Deposit
    x : float
        Position of the vertical line.
    min_swing : float
        Smallest change of phi_1 that counts.
    y_range : (float, float), optional
        Heights to look in (default the whole column).

    Returns
    -------
    dict
        ``count`` (layer pairs), ``wavelength`` (mean distance between
        successive maxima, NaN with fewer than two), ``swing`` (mean change of
        phi_1 between successive extremes), ``swings`` (all of them) and
        ``maxima`` (heights).
    """
    y, phi = vertical_profile(deposit, x)
    if y_range is not None:
        sel = (y >= y_range[0]) & (y <= y_range[1])
        y, phi = y[sel], phi[sel]
    tp = _turning_points(phi, min_swing)
    maxima = [y[k] for k, kind in tp if kind == 1]
    # count maxima with a confirmed minimum on both sides
    kinds = [kind for _, kind in tp]
    pairs = sum(1 for a in range(1, len(kinds) - 1) if kinds[a] == 1)
    swings = np.abs(np.diff([phi[k] for k, _ in tp])) if len(tp) > 1 else np.array([])
    return dict(count=int(pairs),
                wavelength=float(np.mean(np.diff(maxima))) if len(maxima) > 1 else math.nan,
                swing=float(np.mean(swings)) if swings.size else 0.0,
                swings=swings.tolist(), maxima=[float(m) for m in maxima])


def segregation_front(deposit, y=None):
    """Where along the slope species 1 gives way to species 2, and how sharply.

    Along the horizontal line at height ``y`` (default: 3/4 of the lowest
    surface height, a line through the upper part of the fill), the change
    of phi_1(x) is taken between its values at the two ends of the line, and
    each level is located where phi_1 first reaches it coming from the wall.

    Returns
    -------
    dict
        ``y``, ``phi_wall`` and ``phi_pour`` (phi_1 at the ends of the line),
        ``position`` (where phi_1 crosses half-way), ``width`` (distance
        between the 10% and 90% points of the change), all NaN if the line
        is empty.
    """
    if y is None:
        top = deposit.surface_height()
        y = 0.75 * float(top.min())
    xs, phi = horizontal_profile(deposit, y)
    out = dict(y=float(y), phi_wall=math.nan, phi_pour=math.nan, position=math.nan,
               width=math.nan)
    if xs.size < 3:
        return out
    lo, hi = float(phi[0]), float(phi[-1])
    out.update(phi_wall=lo, phi_pour=hi)
    if abs(hi - lo) < 1e-12:
        return out
    # first crossing of each level, coming from the wall
    frac = (phi - lo) / (hi - lo)

    def crossing(level):
        k = int(np.argmax(frac >= level))
        if k == 0:
            return float(xs[0])
        f0, f1 = frac[k - 1], frac[k]
        return float(xs[k - 1] + (level - f0) / (f1 - f0) * (xs[k] - xs[k - 1]))

    out.update(position=crossing(0.5), width=crossing(0.9) - crossing(0.1))
    return out
