"""The default size of a cylinder's deposit section for ``fg.CylindricalSilo`` without
``height`` or ``nz``: the configs' rule (:func:`~fipy_granular.numerics.state.fill_height`,
:func:`~fipy_granular.numerics.state.default_rows`), in the mixture's units; and the
memory check naming the argument that sets the finer direction."""

import math

import numpy as np

from ...config.base import LIMITS, check_memory, column_sizes
from ...config.run import DEFAULT_RISE
from ...numerics.state import fill_height, heap_line

__all__ = ["default_height", "check_section_memory", "margin"]



def margin(feed_total, spout_radius, v=1.0, d=1.0):
    """The room a section keeps over the fill's height: 5 d, or the rolling layer the feed
    makes at the spout, ``(Q1 + Q2) / (2 pi r_s v)``, if thicker (the first steps may lay
    it in the spout ring at once; a config with a feed of 3000 v d^2 in a 20 d silo ran
    into the top of its own default height), at most ``LIMITS["influx"]`` d, the 2-D silo's
    largest margin (its peak feed, at most that many ``v d``).  The configs' plan and the
    API's default."""
    layer = feed_total / (2.0 * math.pi * spout_radius * v)
    return max(5.0 * d, min(layer, LIMITS["influx"] * d))


def default_height(mixture, radius, spout_radius, r, area, floor, initial, feed,
                   rise=None):
    """The section height a fill rising ``rise`` (default :data:`~fipy_granular.config.run.DEFAULT_RISE` d) over
    its cone needs, as a config's plan (``geometries/cylinder/schema.py``) computes it:
    the cone at the mean repose angle from the wall's foot filled over the rings of
    ``area``, plus ``rise`` over the annulus, the steepest angle's cone, and a margin; rounded
    up to a whole grain size (:func:`margin` over it).  ``r`` the ring centres, ``floor``
    and ``initial`` on them, ``feed`` the pair ``(Q1, Q2)``."""
    d = mixture.grain_size
    rise = DEFAULT_RISE * d if rise is None else rise
    angles = mixture.angles
    cone = heap_line(floor, floor[-1], math.tan(0.5 * (angles[0] + angles[1])), radius - r)
    annulus = math.pi * (radius - spout_radius) * (radius + spout_radius)
    poured = float((np.maximum(cone - initial, 0.0) * area).sum()) + rise * annulus
    need = fill_height(initial, floor[-1], math.tan(max(angles)), radius - r, poured,
                       annulus, margin(sum(feed), spout_radius, mixture.v, d))
    return math.ceil(need / d) * d


def check_section_memory(silo, given):
    """Refuse a section of ``silo.nr x silo.nz`` cells that does not fit in the memory
    (:func:`~fipy_granular.config.base.check_memory`), naming ``nr`` or ``nz`` where given
    (``given``: the constructor's arguments), else ``height`` or ``radius``."""
    order = ("nr", "radius") if silo.nr > silo.nz else ("nz", "height", "radius")
    name = next(k for k in order if given[k] is not None)
    check_memory(column_sizes(silo.nr, silo.nz, 0, False)["memory_bytes"], name, given[name],
                 f"{silo.nr} x {silo.nz} deposit cells")
