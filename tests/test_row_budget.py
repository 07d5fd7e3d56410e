"""The default rows past a cell budget (issue 18, defaults at every size).

A 3000 d silo with the defaults had 6000 x 9204 deposit cells, 8.8 GB.  Past
:data:`~fipy_granular.numerics.state.ROW_BUDGET` cells the default rows grow coarser than
d/2, up to :data:`~fipy_granular.numerics.state.COARSEST_ROW` = 2 d.  The evidence is
``scripts/grid_convergence.py`` (README, "The grid follows the width"): with the default
"mixed" surface renewal the surface flow reads the layer store, never the rows, so the
dynamics do not change (tested below: the same steps and surface to 1e-9 d) and only the
record of the layers blurs.  A "stacked" renewal reads the rows; its rows stay d/2."""

import math

import numpy as np
import pytest

import fipy_granular as fg
import fipy_granular.numerics.state as state
from fipy_granular.config.api import resolve
from fipy_granular.geometries import geometry_of
from fipy_granular.numerics.state import COARSEST_ROW, ROW_BUDGET, default_rows


def test_under_the_budget_the_rows_are_d_over_2_as_before():
    assert default_rows(207.0) == default_rows(207.0, columns=200) == 414
    lab = resolve({"silo": {"length": 1000.0}})["silo"]          # the lab cell: 6.3e6 cells
    assert lab["ny"] == math.ceil(2 * lab["height"]) and lab["nx"] * lab["ny"] <= ROW_BUDGET
    default = resolve({})["silo"]                                 # the built-in default
    assert default["ny"] == math.ceil(2 * default["height"])


def test_past_the_budget_rows_coarsen_to_fit_but_never_past_2_d():
    # between: as many rows as the budget allows
    nx = 4000
    rows = default_rows(3000.0, columns=nx)
    assert rows == ROW_BUDGET // nx == 2500 and 3000.0 / rows <= COARSEST_ROW
    # far past: rows of 2 d, over the budget rather than coarser
    assert default_rows(3000.0, columns=20000) == 1500
    cfg = resolve({"silo": {"length": 3000.0}})
    s = cfg["silo"]
    assert s["ny"] == math.ceil(s["height"] / COARSEST_ROW)      # 6000 x 2301
    notes = geometry_of(cfg).notes(cfg)
    assert any(n.startswith(f"silo.ny = {s['ny']}: rows of 2 d, not d/2 (6,000 x "
                            f"{math.ceil(2 * s['height']):,} cells would pass the default "
                            f"budget of {ROW_BUDGET:,})") for n in notes), notes
    # a given ny is kept, and no note
    given = resolve({"silo": {"length": 3000.0, "ny": 9000}})
    assert given["silo"]["ny"] == 9000
    assert not any("budget" in n for n in geometry_of(given).notes(given))


def test_a_stacked_renewal_keeps_rows_of_d_over_2():
    s = resolve({"silo": {"length": 3000.0, "surface_renewal": "stacked"}})["silo"]
    assert s["ny"] == math.ceil(2 * s["height"])


def test_the_cylinder_follows_the_same_rule():
    cfg = resolve({"cylinder": {"radius": 1500.0}})
    c = cfg["cylinder"]
    assert c["nr"] * c["nz"] <= ROW_BUDGET < c["nr"] * math.ceil(2 * c["height"])
    assert any(n.startswith(f"cylinder.nz = {c['nz']}: rows of") for n in
               geometry_of(cfg).notes(cfg))


def test_the_python_api_takes_the_configs_rows(monkeypatch):
    """Under a small budget (so the model is small): ``fg.Silo`` and ``fg.CylindricalSilo``
    without ny/nz take the configs' coarsened rows."""
    monkeypatch.setattr(state, "ROW_BUDGET", 50_000)
    mix = fg.presets.stratification()                            # d = 1
    cfg = resolve({"silo": {"length": 100.0}, "run": {"rise": 50.0}})["silo"]
    silo = fg.Silo(mix, 100.0)
    assert (silo.height, silo.ny) == (cfg["height"], cfg["ny"])
    assert silo.ny == 50_000 // 200 < math.ceil(2 * silo.height)
    cyl_cfg = resolve({"cylinder": {"radius": 100.0}, "run": {"rise": 50.0}})["cylinder"]
    cyl = fg.CylindricalSilo(mix, 100.0)
    assert (cyl.height, cyl.nz) == (cyl_cfg["height"], cyl_cfg["nz"])
    assert cyl.nz < math.ceil(2 * cyl.height)


def test_coarse_rows_leave_the_dynamics_and_record_the_same_layers():
    """The default fill on rows of d/2 and of 2 d: the same steps, the surface the same to
    1e-9 d (the rows enter only through the store's refills from the stack: 3e-11 d here),
    the same layer count and the wavelength within a row; the swing recorded is lower."""
    mix = fg.presets.stratification()
    runs = []
    for ny in (414, 104):                                        # rows of 0.5 d and 1.99 d
        silo = fg.Silo(mix, 100.0, nx=200, height=207.0, ny=ny)
        silo.run(until=fg.fill_duration(mix, 100.0, 50.0, silo.feed))
        runs.append(silo)
    fine, coarse = runs
    assert fine.steps == coarse.steps
    assert np.max(np.abs(fine.h - coarse.h)) < 1e-9
    for silo in runs:
        for sp in silo.mass_balance().values():
            assert abs(sp["relative_residual"]) < 1e-12
    a, b = fg.layer_measurement(fine), fg.layer_measurement(coarse)
    assert a["count"] == b["count"] == 5
    assert abs(b["wavelength"] / a["wavelength"] - 1) < 0.01   # 0.35% measured (README 0.2%)
    assert b["swing"] < a["swing"]


def test_a_stacked_renewal_on_rows_thicker_than_half_its_layer_gets_a_note():
    """The stacked memory reads the rows (docs/model.md, section 6.11): rows of 2 d under a
    layer of 1 d say so; the default rows (d/2) do not."""
    thick = resolve({"silo": {"length": 40.0, "surface_renewal": "stacked", "ny": 40}})
    assert any(n.startswith("silo.surface_renewal = 'stacked' reads the rows: rows of ")
               for n in geometry_of(thick).notes(thick))
    fine = resolve({"silo": {"length": 40.0, "surface_renewal": "stacked"}})
    mixed = resolve({"silo": {"length": 40.0, "ny": 40}})
    for cfg in (fine, mixed):
        assert not any("reads the rows" in n for n in geometry_of(cfg).notes(cfg))


def test_a_dry_run_expected_to_step_long_says_how_cells_of_d_save_time(monkeypatch):
    """Past :data:`fipy_granular.run.report.SLOW_SECONDS` of expected stepping (set to 0 here,
    so a small config shows it), a default grid gets the hint of cells of d; a given nx
    does not."""
    import fipy_granular.run.report as report
    monkeypatch.setattr(report, "SLOW_SECONDS", 0.0)
    lines = report.dry_run({"silo": {"length": 40.5}, "run": {"rise": 2.0}})
    assert lines[-1] == ("note: silo.nx = 41 (cells of d, not d/2) steps about 5 times faster "
                         "(4.6-5.3 measured at 375 and 1000 d) for a layer wavelength 2.8% "
                         "longer (README, 'The grid follows the width')")
    given = report.dry_run({"silo": {"length": 40.5, "nx": 100}, "run": {"rise": 2.0}})
    assert given[-1].startswith("expected time:")
    monkeypatch.setattr(report, "SLOW_SECONDS", 1e9)
    assert report.dry_run({"silo": {"length": 40.5}, "run": {"rise": 2.0}})[-1].startswith(
        "expected time:")
