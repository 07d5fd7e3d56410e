"""The series in physical coordinates: ``run.coordinates = "physical"`` (issue 18).

A config with ``[units]`` may ask for its ParaView series with the points in
metres: the silo's VTK and XDMF frames, the cylinder's frames and 3-D view,
the drum's series.  Each file written is read back (pyvista, meshio) and its
points checked against the grain-unit run's points times the grain size of
the config (0.8 mm, read from the config's own string, not from the package);
the arrays and the times are those of the grain-unit run, bit for bit.  The
default (no key, or ``"grains"``) writes the files as always and leaves the
resolved config (its hash) as it was.
"""

import numpy as np
import pytest

from fipy_granular.config.api import config_hash, resolve
from fipy_granular.errors import ConfigError
from fipy_granular.run.job import run_job

#: the grain size of the configs below, in metres (their "0.8 mm")
D = 0.8e-3

SILO = {"units": {"grain_size": "0.8 mm"}, "silo": {"length": "16 mm", "nx": 40},
        "run": {"rise": "4 mm", "frames": 2, "pictures": False}}


def _config(base, **run):
    cfg = {k: dict(v) for k, v in base.items()}
    cfg["run"].update(run)
    return cfg


def _pair(tmp_path, base, **run):
    """The output directories of ``base`` run in grain and in physical coordinates."""
    outs = []
    for coords in ("grains", "physical"):
        out = tmp_path / coords
        run_job(_config(base, coordinates=coords, **run), out, quiet=True)
        outs.append(out)
    return outs


def _same_arrays(a, b):
    for data in ("point_data", "cell_data"):
        got, want = getattr(b, data), getattr(a, data)
        assert sorted(got.keys()) == sorted(want.keys())
        for name in want.keys():
            assert np.array_equal(np.asarray(got[name]), np.asarray(want[name]), equal_nan=True)
            assert np.asarray(got[name]).dtype == np.asarray(want[name]).dtype
    assert np.array_equal(b.field_data["time"], a.field_data["time"])


def test_silo_vtk_points_in_metres(tmp_path):
    import pyvista as pv
    grains, physical = _pair(tmp_path, SILO, output="vtk")
    for name in ("deposit_00002.vti", "surface_00002.vtp"):
        a, b = pv.read(grains / name), pv.read(physical / name)
        assert np.allclose(b.points, a.points * D, rtol=1e-14, atol=0.0), name
        _same_arrays(a, b)
    dep = pv.read(physical / "deposit_00002.vti")
    # the cell spans [0, L] = [0, 16 mm] (L * d with L = 20 grains)
    assert dep.bounds[1] == pytest.approx(20 * D, rel=1e-14)
    assert (physical / "deposit.pvd").read_bytes() == (grains / "deposit.pvd").read_bytes()


def test_silo_xdmf_points_in_metres(tmp_path):
    from fipy_granular.io.xdmf import read_series
    grains, physical = _pair(tmp_path, SILO, output="xdmf")
    pa, ca, fa = read_series(grains / "deposit.xdmf")
    pb, cb, fb = read_series(physical / "deposit.xdmf")
    assert np.allclose(pb, pa * D, rtol=1e-14, atol=0.0)
    assert pb[:, 0].max() == pytest.approx(20 * D, rel=1e-14)  # x = L = 16 mm
    assert np.array_equal(ca, cb)
    assert [t for t, _ in fb] == [t for t, _ in fa]  # times unchanged (1/gamma)
    for (_, a), (_, b) in zip(fa, fb):
        for name in a:
            assert np.array_equal(a[name], b[name], equal_nan=True)


def test_the_default_writes_as_always(tmp_path):
    """No key and ``"grains"`` are one config (one hash, the key left out) and one set of
    files, byte for byte."""
    plain = resolve(SILO)
    assert "coordinates" not in plain["run"]
    assert config_hash(resolve(_config(SILO, coordinates="grains"))) == config_hash(plain)
    assert resolve(_config(SILO, coordinates="physical"))["run"]["coordinates"] == "physical"
    run_job(SILO, tmp_path / "plain", quiet=True)
    run_job(_config(SILO, coordinates="grains"), tmp_path / "grains", quiet=True)
    for name in ("deposit_00002.vti", "surface_00002.vtp", "deposit.pvd"):
        assert (tmp_path / "plain" / name).read_bytes() == \
            (tmp_path / "grains" / name).read_bytes(), name


def test_scale_one_is_the_dataset_itself():
    import pyvista as pv
    from fipy_granular.io.vtk import scale_points
    line = pv.lines_from_points(np.array([[0.0, 1.0, 0.0], [2.0, 3.0, 0.0]]))
    assert scale_points(line, 1.0) is line
    scaled = scale_points(line, 1e-3)
    assert np.array_equal(line.points, [[0.0, 1.0, 0.0], [2.0, 3.0, 0.0]])  # not changed
    assert np.allclose(scaled.points, [[0.0, 1e-3, 0.0], [2e-3, 3e-3, 0.0]], rtol=1e-15)


@pytest.mark.parametrize("run, message", [
    ({"coordinates": "physical"}, r"^run\.coordinates = 'physical': needs \[units\] grain_size"),
    ({"coordinates": "metres"}, r"^run\.coordinates = 'metres': must be 'grains' or 'physical'"),
])
def test_bad_coordinates_are_one_line(run, message):
    with pytest.raises(ConfigError, match=message):
        resolve({"run": run})


def test_cylinder_frames_and_view_in_metres(tmp_path):
    import pyvista as pv
    base = {"units": {"grain_size": "0.8 mm"},
            "cylinder": {"radius": "16 mm", "spout_radius": "1.6 mm", "nr": 36},
            "run": {"rise": "2.4 mm", "frames": 1, "pictures": False}}
    grains, physical = _pair(tmp_path, base)
    for name in ("deposit_00001.vti", "surface_00001.vtp", "silo3d.vtu"):
        a, b = pv.read(grains / name), pv.read(physical / name)
        assert np.allclose(b.points, a.points * D, rtol=1e-14, atol=1e-18), name
        _same_arrays(a, b)
    view = pv.read(physical / "silo3d.vtu")
    # the swept section reaches the wall, r_w = 20 grains = 16 mm
    r = np.hypot(view.points[:, 0], view.points[:, 1])
    assert r.max() == pytest.approx(20 * D, rel=1e-12)


def test_drum_series_in_metres(tmp_path):
    import pyvista as pv
    base = {"units": {"grain_size": "0.8 mm"}, "drum": {"radius": "8 mm", "n": 40},
            "run": {"rotations": 0.05, "frames": 1, "pictures": False}}
    grains, physical = _pair(tmp_path, base)
    for name in ("bed_00001.vts", "surface_00001.vtp"):
        a, b = pv.read(grains / name), pv.read(physical / name)
        assert np.allclose(b.points, a.points * D, rtol=1e-14, atol=1e-18), name
        _same_arrays(a, b)
    bed = pv.read(physical / "bed_00001.vts")
    assert np.hypot(bed.points[:, 0], bed.points[:, 1]).max() == pytest.approx(10 * D, rel=1e-12)
