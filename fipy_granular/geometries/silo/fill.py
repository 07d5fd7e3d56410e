"""How long a 2-D fill pours: :func:`fill_duration` (the time to a given rise)."""

import math

import numpy as np

from ...config.base import (LENGTH, RISE, SLOPE_CELLS, check_feed_rates, check_memory, column_sizes,
                            columns_lead)
from ...config.run import DEFAULT_RISE
from ...errors import ParameterError, quote
from ...numerics.state import area_to_heap, fill_height, heap_line
from ...physics.feed import as_schedule
from ...physics.mixture import Mixture

__all__ = ["fill_duration", "default_height", "check_deposit_memory"]



def default_height(mixture, length, x, floor, initial, schedule, rise=None):
    """The deposit height of ``fg.Silo(..., height=None)``: what a fill rising ``rise``
    (default :data:`~fipy_granular.config.run.DEFAULT_RISE` grain sizes, the configs' ``run.rise``) over its heap
    needs, by the configs' rule (:func:`~fipy_granular.numerics.state.fill_height`: the
    steepest repose angle's heap from the wall, the poured area over the width, a margin
    of 5 d or the peak feed's rolling layer ``J / v``), rounded up to a whole grain size.

    ``x`` the cell centres, ``floor`` and ``initial`` the floor and the initial surface
    on them (:func:`~fipy_granular.numerics.state.start_surface`), ``schedule`` the feed.
    """
    d = mixture.grain_size
    rise = DEFAULT_RISE * d if rise is None else rise
    angles = mixture.angles
    heap = heap_line(floor, floor[0], math.tan(0.5 * (angles[0] + angles[1])), x)
    poured = area_to_heap(heap, initial, length, len(x)) + rise * length
    margin = max(5.0 * d, schedule.max_rate() / mixture.v)
    need = fill_height(initial, floor[0], math.tan(max(angles)), x, poured, length, margin)
    return math.ceil(need / d) * d


def fill_duration(mixture, length, rise, feed, floor=None, initial=None, nx=1000):
    """Time to pour until the surface has risen ``rise`` over a heap resting on the wall.

    The poured area is the area between the initial surface and the heap
    line at the mean repose angle ``(theta11 + theta22) / 2`` rising from the
    wall's foot (where the heap's toe reaches the wall), plus ``rise L``; the
    duration is that area over the influx ``J_1 + J_2``.  For an empty flat
    silo this is ``(tan(theta) L^2 / 2 + rise L) / J`` (about
    ``(0.45 L^2 + rise L) / J`` for the presets).  Approximate: the real heap
    is not straight.

    Parameters
    ----------
    mixture : Mixture
    length, rise : float
        Width L of the silo and the rise wanted (lengths): L in ``fg.Silo``'s range
        (1 to 1e6 grain sizes), the rise as a config's ``run.rise`` (> 0, at most 1e6 d).
    feed : (float, float) or schedule
        Influx ``(J_1, J_2)``, or a schedule of :mod:`fipy_granular.physics.feed`
        (the time it takes to pour the area, :meth:`time_to_pour`); checked as
        ``fg.Silo`` checks its feed (:func:`~fipy_granular.config.base.check_feed_rates`).
    floor, initial : callable or array_like, optional
        Floor height and initial surface as functions of x (or values on
        ``nx`` equal cells); default a flat empty silo.
    nx : int
        Cells of the quadrature.

    Returns
    -------
    float
        The duration (time).
    """
    if not isinstance(mixture, Mixture):
        raise ParameterError(f"mixture = {quote(mixture)}: must be a fipy_granular.Mixture")
    # the ranges fg.Silo and the configs check (config/base.py: Range), in grain sizes d
    length = LENGTH.check("length", length, mixture)
    rise = RISE.check("rise", rise, mixture)
    schedule = check_feed_rates(feed, as_schedule(feed), mixture)
    J = sum(float(j) for j in schedule.mean())
    if not hasattr(feed, "time_to_pour") and not isinstance(feed, dict):
        schedule = None  # a pair (J1, J2): the area over J1 + J2
    nx = SLOPE_CELLS.check("nx", nx)  # the configs' silo.nx range (10**9 filled the memory)
    x = (np.arange(nx) + 0.5) * length / nx

    def on_cells(value, default):
        if value is None:
            return np.full(nx, default)
        return np.asarray(value(x) if callable(value) else value, dtype=float) * np.ones(nx)
    b = on_cells(floor, 0.0)
    h0 = np.maximum(on_cells(initial, 0.0), b)
    t11, t22, _, _ = mixture.angles
    heap = heap_line(b, b[0], math.tan(0.5 * (t11 + t22)), x)
    area = area_to_heap(heap, h0, length, nx)
    if schedule is not None:  # the time the schedule takes to pour it, exactly
        return schedule.time_to_pour(area + rise * length)
    return (area + rise * length) / J


def check_deposit_memory(silo, given):
    """Refuse a deposit of ``silo.nx x silo.ny`` cells that does not fit in the memory
    (:func:`~fipy_granular.config.base.check_memory`, the configs' check), naming the
    argument that sets the direction with more cells (:func:`~fipy_granular.config.base.
    columns_lead`, the configs' rule): ``nx`` or ``ny`` where given (``given``: the
    constructor's arguments), else ``height`` or ``length``, which set their defaults."""
    order = ("nx", "length") if columns_lead(silo.nx, silo.ny) else ("ny", "height", "length")
    name = next(k for k in order if given[k] is not None)
    check_memory(column_sizes(silo.nx, silo.ny, 0, False)["memory_bytes"], name, given[name],
                 f"{silo.nx} x {silo.ny} deposit cells")
