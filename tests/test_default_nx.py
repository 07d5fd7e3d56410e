"""The default grid follows the silo's width: 2 cells per grain size (issue 18).

``silo.nx`` and ``cylinder.nr`` default to
:func:`fipy_granular.numerics.state.default_cells` of the width (the wall
radius); the configs, their dry runs and the Python API (``fg.Silo``,
``fg.CylindricalSilo``) take the one rule.  The built-in default run keeps its
200 cells (and so its results and its config hash), a config that gives ``nx``
keeps it, and the wavelength at the default resolution is measured against a
finer and a coarser grid (README, "Grid"; ``scripts/nx_convergence.py``).
"""

import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.analysis import layer_measurement
from fipy_granular.config.api import build, config_hash, estimate, resolve
from fipy_granular.numerics.state import CELLS_PER_GRAIN, default_cells


@pytest.mark.parametrize("length, nx", [(100.0, 200), (375.0, 750), (37.5, 75), (1000.0, 2000),
                                        (1.0, 3), (10.2, 21)])
def test_the_default_nx_is_two_cells_per_grain(length, nx):
    """nx = ceil(2 L), at least 3: a cell of at most half a grain whatever the width."""
    cfg = resolve({"silo": {"length": length}})
    assert cfg["silo"]["nx"] == nx == max(3, math.ceil(CELLS_PER_GRAIN * length))
    assert length / nx <= 0.5 or nx == 3


def test_the_issue_s_lab_cell_gets_half_grain_cells():
    """A 30 cm cell of 0.8 mm grains (375 d) had 200 cells of 1.9 grains; now 750 of d/2."""
    cfg = resolve({"units": {"grain_size": "0.8 mm"}, "silo": {"length": "30 cm"}})
    assert cfg["silo"]["length"] == pytest.approx(375.0, rel=1e-12)
    assert cfg["silo"]["nx"] == 750
    assert cfg["silo"]["length"] / cfg["silo"]["nx"] == pytest.approx(0.5, rel=1e-12)


def test_the_built_in_default_keeps_its_grid_and_hash():
    """The built-in default (L = 100 d) resolves to what it resolved to with nx = 200 given:
    the same config, the same hash, so the same run bit for bit."""
    plain, given = resolve({}), resolve({"silo": {"nx": 200}})
    assert plain == given and config_hash(plain) == config_hash(given)
    cyl, cyl_given = resolve({"cylinder": {}}), resolve({"cylinder": {"nr": 200}})
    assert cyl == cyl_given and config_hash(cyl) == config_hash(cyl_given)


def test_a_given_nx_is_kept():
    cfg = resolve({"silo": {"length": 1000.0, "nx": 1000}, "run": {"rise": 300.0}})
    assert cfg["silo"]["nx"] == 1000
    assert resolve({"cylinder": {"radius": 375.0, "nr": 120}})["cylinder"]["nr"] == 120


def test_a_bad_width_is_named_not_the_default_nx():
    from fipy_granular.errors import ConfigError
    with pytest.raises(ConfigError, match=r"^silo\.length = 0\.5: must lie in \[1,"):
        resolve({"silo": {"length": 0.5}})
    with pytest.raises(ConfigError, match=r"^cylinder\.radius = 0\.5: must lie in \[1,"):
        resolve({"cylinder": {"radius": 0.5, "spout_radius": 0.2}})


def test_the_dry_run_counts_the_default_grid():
    """The estimate (the dry run's numbers) uses the resolved default: 750 x ny cells."""
    cfg = resolve({"silo": {"length": 375.0}, "run": {"rise": 20.0}})
    est = estimate(cfg)
    assert est["nx"] == 750 and est["cells"] == 750 * cfg["silo"]["ny"]
    narrow = estimate(resolve({"silo": {"length": 375.0, "nx": 375}, "run": {"rise": 20.0}}))
    # twice the cells and half the cell width: about twice the steps (the step ~ dx)
    assert est["steps"] / narrow["steps"] == pytest.approx(2.0, rel=0.05)


def test_the_cylinder_default_follows_the_wall_radius():
    """nr = ceil(2 r_w): dr = (r_w - r_s) / nr <= d/2; radius 100 keeps its 200 rings."""
    for radius, nr in ((100.0, 200), (375.0, 750), (20.0, 40)):
        c = resolve({"cylinder": {"radius": radius}})["cylinder"]
        assert c["nr"] == nr
        assert (c["radius"] - c["spout_radius"]) / c["nr"] <= 0.5


def test_the_python_api_takes_the_same_rule():
    """fg.Silo and fg.CylindricalSilo without nx / nr: the configs' rule, in the model's units
    (a grain of 2 length units here: L = 75 grains, nx = 150)."""
    mix = fg.presets.stratification(v=2.0)
    assert mix.grain_size == 2.0
    silo = fg.Silo(mix, length=150.0, height=40.0, ny=40)
    assert silo.nx == default_cells(75.0) == 150
    assert fg.Silo(mix, 150.0, 60, 40.0, 40).nx == 60  # positional, as always
    cyl = fg.CylindricalSilo(mix, radius=60.0, height=40.0, nz=40)
    assert cyl.nr == default_cells(30.0) == 60
    # and the config of the same width (in grain sizes) resolves to the same cells
    assert resolve({"silo": {"length": 75.0}})["silo"]["nx"] == silo.nx
    # without height: the config's default height (room for run.rise = 50 d), in its units
    assert fg.Silo(mix, length=150.0, ny=40).height == \
        resolve({"silo": {"length": 75.0}})["silo"]["height"] * mix.grain_size


def _mean_wavelength(silo):
    """The layer wavelength (grain sizes) averaged over seven columns, x = 0.2 ... 0.8 L
    (one column's five pairs quantise it by the rows, dy = d/2)."""
    waves = [layer_measurement(silo, x=f * silo.length)["wavelength"]
             for f in (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)]
    return float(np.mean([w for w in waves if w is not None]))


def test_the_default_grid_is_nearer_the_fine_one():
    """The wavelength of the default fill (L = 100 d, rise 50 d) at dx = 2 d, at the default
    d/2 and at d/4: the default's difference from d/4 is under half that of 2 d (the
    convergence table: 12.47, 11.83 and 11.54 d; first order in dx)."""
    waves = {}
    for nx in (50, 200, 400):
        cfg = resolve({"silo": {"nx": nx}, "run": {"vtk": False, "pictures": False}})
        silo, p = build(cfg)
        silo.advance(p["until"])
        waves[nx] = _mean_wavelength(silo)
    print("wavelength / d at nx = 50, 200, 400:", waves)
    coarse, default = abs(waves[50] - waves[400]), abs(waves[200] - waves[400])
    assert default < 0.5 * coarse
    assert default / waves[400] < 0.04  # the table's 2.5%, with room for the rows' quantum


@pytest.mark.parametrize("kind, section, key, size, cells", [
    ("silo", "silo", "length", 375.0, ("nx", 750)),
    ("cylinder", "cylinder", "radius", 300.0, ("nr", 600))])
def test_an_init_file_with_its_size_edited_gets_its_own_grid(kind, section, key, size, cells):
    """``fipy-granular init`` shows the derived grid commented (a stranger's trial: it wrote
    ``nx = 200`` as a key, so an edited length kept 1.9-grain cells); the example itself
    resolves to the default config."""
    import re
    import tomllib
    from fipy_granular.config.api import example_toml
    text = example_toml(kind)
    assert re.search(rf"^# {cells[0]} = 200  #", text, re.M), text
    assert config_hash(resolve(tomllib.loads(text))) == config_hash(resolve(
        {} if kind == "silo" else {kind: {}}))
    edited = re.sub(rf"^{key} = [0-9.]+", f"{key} = {size}", text, flags=re.M)
    assert resolve(tomllib.loads(edited))[section][cells[0]] == cells[1]
