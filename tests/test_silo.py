"""Time-dependent filling: conservation, the steady state, convergence, regimes, output."""


import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular import Silo, layers, presets, segregation_front

ALL = {"case_a": presets.case_a, "case_b": presets.case_b, "case_c": presets.case_c,
       "case_d": presets.case_d, "complete_segregation": presets.complete_segregation,
       "stratification": presets.stratification}


@pytest.mark.parametrize("initial", ["empty", "heap"])
@pytest.mark.parametrize("name", sorted(ALL))
def test_each_species_is_conserved_at_every_frame(name, initial):
    silo = Silo(ALL[name](), 40.0, 80, 70.0, 140, feed=(0.6, 0.4), initial=initial)
    residuals = []
    silo.run(until=900.0, every=100.0,
             on_frame=lambda s: residuals.append([v["relative_residual"]
                                                  for v in s.mass_balance().values()]))
    assert len(residuals) == 9
    assert np.max(np.abs(residuals)) < 1e-10
    # the surface height kept by the flow equals the one of the deposit's books
    np.testing.assert_allclose(silo.h, silo.deposit.surface_height(), rtol=0, atol=1e-9)
    assert silo.R1.min() >= 0 and silo.R2.min() >= 0


def test_fipy_formulation_equals_compiled_kernel():
    """Same steps, same discretisation: FiPy terms and the numba loop agree to round-off."""
    kw = dict(feed=(0.5, 0.5), initial="heap", heap_angle=38.0, stepping="reference")
    a = Silo(presets.stratification(), 30.0, 60, 50.0, 50, **kw)
    b = Silo(presets.stratification(), 30.0, 60, 50.0, 50, backend="fipy", **kw)
    a.advance(25.0)
    b.advance(25.0)
    assert a.steps == b.steps > 100
    for name in ("h", "R1", "R2", "phi1"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.deposit.volume1, b.deposit.volume1, rtol=0, atol=1e-10)


def steady_errors(mixture, nx, length=100.0, **options):
    """Run from a heap near repose until the surface has risen 30 grains."""
    silo = Silo(mixture, length, nx, 180.0, 90, feed=(0.5, 0.5), initial="heap", **options)
    w = silo.rise_rate
    silo.advance(30.0 * mixture.grain_size / w)
    x_face = np.arange(1, nx) * silo.dx
    flux = mixture.v * (silo.R1 + silo.R2)[1:]  # downhill faces carry the cell to their right
    far = x_face > 0.05 * length
    flux_err = np.max(np.abs(flux[far] / (w * x_face[far]) - 1.0))
    exact = fg.steady_fill(mixture, length, 0.5, x=silo.x, exact=True)
    upper = silo.x > 0.1 * length
    phi_err = np.max(np.abs(silo.phi1 - exact.phi1)[upper])
    return flux_err, phi_err


@pytest.mark.parametrize("name", ["case_b", "case_c"])
def test_steady_state_is_reached(name):
    flux_err, phi_err = steady_errors(ALL[name](), 200)
    assert flux_err < 0.01
    assert phi_err < 0.01


@pytest.mark.parametrize("options", [dict(small_angle=True), dict(surface_layer=0.1),
                                     dict(surface_layer=3.0)])
def test_steady_state_does_not_depend_on_angle_option_or_surface_layer(options):
    """docs/model.md, section 4: steady profiles do not depend on arctan vs small angle; nor on the layer."""
    flux_err, phi_err = steady_errors(presets.case_c(), 200, **options)
    assert flux_err < 0.01
    assert phi_err < 0.01


@pytest.mark.parametrize("name", ["case_b", "case_c"])
def test_convergence_rate_of_the_steady_state(name):
    """The composition error falls at first order (upwind cells) as the mesh is refined."""
    sizes = np.array([50, 100, 200])
    errors = np.array([steady_errors(ALL[name](), n)[1] for n in sizes])
    order = -np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 0.9 < order < 1.1


def test_empty_silo_heap_grows_from_the_pour_point_then_rises_uniformly():
    mix = presets.case_b()
    silo = Silo(mix, 50.0, 100, 120.0, 120, feed=(0.5, 0.5))
    w = silo.rise_rate
    toes, times = [], []
    while silo.t < 1600.0:
        silo.advance(silo.t + 50.0)
        heap = np.nonzero(silo.h > mix.grain_size)[0]  # deeper than one grain
        toes.append(silo.x[heap[0]] if heap.size else silo.length)
        times.append(silo.t)
    toes = np.array(toes)
    assert toes[0] > 0.6 * silo.length  # starts at the pour point
    assert np.all(np.diff(toes) <= 1e-12)  # the toe only advances towards the wall
    reached = times[int(np.argmax(toes <= silo.dx))]
    assert reached < 1200.0
    h0 = silo.h.copy()
    silo.advance(silo.t + 400.0)
    rate = (silo.h - h0) / 400.0
    assert np.all(np.abs(rate / w - 1.0) < 0.01)


def test_no_spike_at_the_wall_as_the_mesh_is_refined():
    """Grains go downhill both ways: the wall cell never outgrows its neighbours."""
    for nx in (200, 400, 800):
        silo = Silo(presets.case_b(), 50.0, nx, 120.0, 60, feed=(0.5, 0.5))
        silo.advance(1500.0)
        assert silo.h[0] > 5.0  # the heap has reached the wall and risen there
        spike = silo.h[0] - silo.h[1:6].max()
        assert spike < 0.05 * silo.dx


def test_time_step_follows_the_exchange_rates():
    """Reference stepping, collision rates 60 times gamma: the step shrinks to keep
    rate dt <= 0.1, no blow-up (fast stepping integrates the exchange exactly instead:
    tests/test_stepping.py)."""
    mix = presets.stratification(x0=60.0)
    silo = Silo(mix, 30.0, 60, 60.0, 60, stepping="reference")
    silo.advance(5.0)
    assert silo.steps >= 0.9 * 5.0 * 60.0 / 0.1
    assert abs(silo.mass_balance()["species1"]["relative_residual"]) < 1e-10
    assert silo.R1.min() >= 0 and silo.R2.min() >= 0


def test_surface_can_tilt_towards_the_pour_point():
    """A valley fills from both sides: grains roll uphill-facing faces away from the wall."""
    x = (np.arange(60) + 0.5) * 0.5
    h0 = 5.0 + 0.8 * np.abs(x - 10.0)  # a V: the part near the wall slopes the other way
    silo = Silo(presets.case_b(), 30.0, 60, 60.0, 60, initial=h0)
    silo.advance(400.0)
    assert silo.mass_balance()["species1"]["relative_residual"] < 1e-10
    assert silo.h[:20].min() > h0[:20].min() + 1.0  # the valley has been filled


# ------------------------------------------------------------------ regimes
@pytest.fixture(scope="module")
def regime_runs():
    L = 100.0

    def fill(mix):
        silo = Silo(mix, L, 200, 160.0, 320, feed=(0.5, 0.5))
        silo.advance(fg.fill_duration(mix, L, 50.0, silo.feed))
        return silo
    return {k: fill(ALL[k]()) for k in ("case_b", "complete_segregation", "stratification")}


def test_case_b_continuous_segregation_in_the_deposit(regime_runs):
    silo = regime_runs["case_b"]
    top = silo.h[silo.nx // 2]
    lay = layers(silo.deposit, 50.0, min_swing=0.2, y_range=(0.25 * top, top))
    assert lay["count"] == 0
    front = segregation_front(silo.deposit)
    assert 0.2 < front["phi_wall"] < front["phi_pour"] < 0.8  # both species everywhere
    assert front["width"] > 0.5 * silo.length  # no sharp front


def test_complete_segregation(regime_runs):
    silo = regime_runs["complete_segregation"]
    front = segregation_front(silo.deposit)
    assert front["y"] > 40.0
    assert front["phi_pour"] > 0.95 and front["phi_wall"] < 0.05
    assert front["width"] < 0.25 * silo.length


def test_stratification(regime_runs):
    silo = regime_runs["stratification"]
    top = silo.h[silo.nx // 2]
    lay = layers(silo.deposit, silo.length / 2, min_swing=0.5, y_range=(0.25 * top, top))
    assert lay["count"] >= 4
    assert min(lay["swings"]) > 0.5
    # layers are parallel to the free surface: the maxima met at L/4 and 3L/4
    # are shifted by the surface's rise between them
    def first_maximum_above(x, y0):
        return min(m for m in layers(silo.deposit, x, 0.5)["maxima"] if m > y0)
    rise = silo.h[int(0.75 * silo.nx)] - silo.h[int(0.25 * silo.nx)]
    y_low = first_maximum_above(0.25 * silo.length, 0.5 * silo.h[int(0.25 * silo.nx)])
    y_high = first_maximum_above(0.75 * silo.length, y_low + 0.5 * rise)
    assert abs((y_high - y_low) - rise) < lay["wavelength"]


# ------------------------------------------------------------------ output
def test_pvd_series_reads_back(tmp_path):
    import pyvista as pv
    from fipy_granular.io import read_pvd
    silo = Silo(presets.case_c(), 20.0, 40, 40.0, 40, initial="heap")
    silo.run(until=60.0, output=tmp_path, every=20.0)
    frames = read_pvd(tmp_path / "deposit.pvd")
    assert [t for t, _ in frames] == pytest.approx([0.0, 20.0, 40.0, 60.0])
    assert len(read_pvd(tmp_path / "surface.pvd")) == 4
    grid = pv.read(tmp_path / frames[-1][1])
    fields = silo.deposit.fields()
    for name in ("phi1", "fill", "t_laid", "volume1"):
        np.testing.assert_array_equal(grid.cell_data[name].reshape(silo.ny, silo.nx), fields[name])
    line = pv.read(tmp_path / read_pvd(tmp_path / "surface.pvd")[-1][1])
    for name in ("h", "R1", "R2", "theta", "phi1"):
        np.testing.assert_array_equal(line.point_data[name], getattr(silo, name))
    assert not list(tmp_path.glob(".tmp*"))


def test_fipy_meshes_are_exposed():
    silo = Silo(presets.case_b(), 20.0, 40, 40.0, 30, initial="heap")
    var = silo.deposit.cell_variable("phi1")
    assert var.mesh.numberOfCells == 40 * 30
    np.testing.assert_array_equal(np.asarray(var.value).reshape(30, 40),
                                  silo.deposit.fields()["phi1"])


@pytest.mark.parametrize("kwargs,key", [
    (dict(nx=2), "nx"), (dict(feed=(-1.0, 1.0)), "feed J1"), (dict(initial="full"), "initial"),
    (dict(heap_angle=95.0, initial="heap"), "heap_angle"), (dict(surface_layer=0.0), "surface_layer"),
    (dict(height=10.0, initial="heap"), "height"), (dict(backend="gpu"), "backend"),
])
def test_bad_silo_parameters(kwargs, key):
    base = dict(mixture=presets.case_b(), length=20.0, nx=40, height=40.0, ny=40)
    base.update(kwargs)
    with pytest.raises(fg.ParameterError, match=f"^{key}"):
        Silo(**base)
