"""``fg.Silo`` without ``height`` or ``ny`` (issue 18: "defaults for height/ny ... in the
Python API"): the configs' rule, in the mixture's units (README, "Python API").

Each default is checked against a config resolved independently (``silo.height`` and
``silo.ny`` of :func:`fipy_granular.config.api.resolve`, the configs' own plan), and a
silo built with it holds the fill it was sized for.
"""

import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.config.api import resolve
from fipy_granular.errors import ParameterError
from fipy_granular.physics.feed import Square


@pytest.mark.parametrize("length, feed, raw_feed", [
    (100.0, (0.5, 0.5), {}),
    (37.0, (0.3, 0.9), {"J1": 0.3, "J2": 0.9}),
    (60.0, Square(4.0, 4.0, period=50.0), {"kind": "square", "J1": 4.0, "J2": 4.0,
                                           "period": 50.0}),   # margin: the peak 8 d > 5 d
])
def test_default_height_and_rows_are_the_configs(length, feed, raw_feed):
    cfg = resolve({"silo": {"length": length}, "feed": raw_feed})
    silo = fg.Silo(fg.presets.stratification(), length, feed=feed)
    assert silo.height == cfg["silo"]["height"] and silo.ny == cfg["silo"]["ny"]
    assert silo.nx == cfg["silo"]["nx"]


def test_the_defaults_follow_the_mixtures_units():
    """The same silo in units where the grain size is d = 0.5 (gamma doubled): the width,
    the feed (v d) and so the height scale with d, the rows stay 2 per grain size."""
    base = fg.presets.stratification()
    half = base.with_params(gamma=2.0 * base.gamma)
    d = half.grain_size
    assert d == pytest.approx(0.5 * base.grain_size)
    a = fg.Silo(base, 80.0, feed=(0.5, 0.5))
    b = fg.Silo(half, 80.0 * d, feed=(0.5 * half.v * d, 0.5 * half.v * d))
    assert b.height == pytest.approx(a.height * d, rel=1e-12)
    assert (b.nx, b.ny) == (a.nx, a.ny)


def test_a_silo_with_the_default_height_holds_the_default_rise():
    """Filled for the rise the default makes room for (50 d over the heap, the configs'
    run.rise): the surface stays below the height, nothing refused, and the deposit holds
    every grain poured (mass balance to round-off)."""
    mix = fg.presets.stratification()
    silo = fg.Silo(mix, 40.0, nx=40)
    until = fg.fill_duration(mix, 40.0, 50.0 * mix.grain_size, silo.feed)
    silo.advance(until)
    assert float(np.max(silo.deposit.surface_height())) < silo.height
    poured = sum(silo.feed) * silo.t
    held = sum(silo.deposit.totals()) + float(np.sum(silo.R1 + silo.R2)) * silo.dx
    assert held == pytest.approx(poured, rel=1e-9)


def test_a_default_too_large_for_the_memory_names_the_argument_that_sets_it(monkeypatch):
    import fipy_granular.config.base as base
    monkeypatch.setattr(base, "available_memory", lambda: 2e9)
    mix = fg.presets.stratification()
    with pytest.raises(ParameterError, match=r"^length = 3000\.0: 6000 x \d+ deposit cells"):
        fg.Silo(mix, 3000.0)
    # past the cell budget the default rows are 2 d (numerics.state.default_rows)
    with pytest.raises(ParameterError, match=r"^height = 400000\.0: 200 x 200000 deposit"):
        fg.Silo(mix, 100.0, height=4e5)
    with pytest.raises(ParameterError, match=r"^ny = 200000: 200 x 200000 deposit"):
        fg.Silo(mix, 100.0, height=200.0, ny=200000)
    assert math.isfinite(fg.Silo(mix, 100.0).height)


@pytest.mark.parametrize("radius, raw", [(50.0, {}), (23.0, {"spout_radius": 3.0})])
def test_the_cylinders_default_height_and_rows_are_the_configs(radius, raw):
    cfg = resolve({"cylinder": {"radius": radius, **raw}})
    c = cfg["cylinder"]
    cyl = fg.CylindricalSilo(fg.presets.stratification(), radius,
                             spout_radius=raw.get("spout_radius"))
    assert (cyl.height, cyl.nz, cyl.nr) == (c["height"], c["nz"], c["nr"])


def test_a_cylinders_default_too_large_for_the_memory_names_the_argument(monkeypatch):
    import fipy_granular.config.base as base
    monkeypatch.setattr(base, "available_memory", lambda: 1e8)
    mix = fg.presets.stratification()
    with pytest.raises(ParameterError, match=r"^radius = 2000\.0: 4000 x \d+ deposit cells"):
        fg.CylindricalSilo(mix, 2000.0)
    with pytest.raises(ParameterError, match=r"^nz = 100000: 100 x 100000 deposit cells"):
        fg.CylindricalSilo(mix, 50.0, height=60.0, nz=100000)
