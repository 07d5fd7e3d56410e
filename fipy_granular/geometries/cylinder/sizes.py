"""The default size of a cylinder's deposit section for ``fg.CylindricalSilo`` without
``height`` or ``nz``: the configs' rule (:func:`~fipy_granular.numerics.state.fill_height`,
:func:`~fipy_granular.numerics.state.default_rows`), in the mixture's units; the
memory check naming the argument that sets the finer direction; and the checks of
``fg.fill_duration_cylindrical``'s arguments (:func:`check_fill`)."""

import math

import numpy as np

from ...config.base import (FEED3D, LENGTH, LIMITS, MIN_FEED3D, RISE, check_memory,
                            column_sizes, columns_lead)
from ...config.run import DEFAULT_RISE
from ...errors import ParameterError, check_positive, quote
from ...numerics.state import fill_height, heap_line
from ...physics.mixture import Mixture

__all__ = ["default_height", "check_section_memory", "margin", "check_fill", "check_spout",
           "check_feed"]



def check_spout(mixture, radius, spout_radius=None):
    """``(r_w, r_s)``: the radius in :data:`~fipy_granular.config.base.LENGTH`, the spout
    (default 2 d) > 0 and inside it; one rule for ``fg.CylindricalSilo`` and
    :func:`check_fill` (a one-line :class:`ParameterError` naming the argument)."""
    rw = LENGTH.check("radius", radius, mixture)
    rs = (2.0 * mixture.grain_size if spout_radius is None
          else check_positive("spout_radius", spout_radius))
    if rs >= rw:
        given = quote(spout_radius) if spout_radius is not None else f"{rs:g} (the default, 2 d)"
        raise ParameterError(f"spout_radius = {given}: must be smaller than radius = {rw:g}")
    return rw, rs


def check_feed(mixture, feed):
    """``(Q1, Q2)`` of a cylinder's feed: each in :data:`~fipy_granular.config.base.FEED3D`,
    their sum in ``MIN_FEED3D`` (the mixture's units; one rule for ``fg.CylindricalSilo``
    and :func:`check_fill`)."""
    try:
        Q1, Q2 = feed
    except (TypeError, ValueError):
        raise ParameterError(f"feed = {quote(feed)}: must be a pair (Q1, Q2)") from None
    Q1, Q2 = (FEED3D.check(name, val, mixture)  # v d^2 of the mixture; numbers only
              for name, val in (("feed Q1", Q1), ("feed Q2", Q2)))
    MIN_FEED3D.check("feed", Q1 + Q2, mixture, shown=feed, what=f"Q1 + Q2 = {Q1 + Q2:.3g} ")
    return Q1, Q2


def check_fill(mixture, radius, rise, feed, spout_radius=None):
    """``(r_w, rise, r_s, Q1 + Q2)`` of ``fg.fill_duration_cylindrical``'s arguments, checked
    as ``fg.CylindricalSilo`` checks them (the configs' ranges, :class:`~fipy_granular.
    config.base.Range`, in the mixture's units): the radius in :data:`~fipy_granular.config.
    base.LENGTH`, the spout (default 2 d) > 0 and inside it, each of ``(Q1, Q2)`` in
    :data:`~fipy_granular.config.base.FEED3D` and their sum in ``MIN_FEED3D``; the rise as a
    config's ``run.rise`` (:data:`RISE`).  A one-line :class:`ParameterError` naming the
    argument."""
    if not isinstance(mixture, Mixture):
        raise ParameterError(f"mixture = {quote(mixture)}: must be a fipy_granular.Mixture")
    rw, rs = check_spout(mixture, radius, spout_radius)
    rise = RISE.check("rise", rise, mixture)
    Q1, Q2 = check_feed(mixture, feed)
    return rw, rise, rs, Q1 + Q2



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
    (``given``: the constructor's arguments), else ``height`` or ``radius``: the direction
    with more cells (:func:`~fipy_granular.config.base.columns_lead`, the configs' rule)."""
    order = ("nr", "radius") if columns_lead(silo.nr, silo.nz) else ("nz", "height", "radius")
    name = next(k for k in order if given[k] is not None)
    check_memory(column_sizes(silo.nr, silo.nz, 0, False)["memory_bytes"], name, given[name],
                 f"{silo.nr} x {silo.nz} deposit cells")
