"""The discharge's fast paths compute what the plain ones do, bit for bit (docs/model.md,
section 5.4): the kinematic field's one factorisation against FiPy's own solve of every row,
and the step's loops over the rows that hold grains against a grid with no empty row."""

import numpy as np
import pytest

from fipy_granular.geometries.discharge import bounds
from fipy_granular.geometries.discharge import kinematic as kin
from fipy_granular.geometries.discharge.model import Discharge
from fipy_granular.physics import presets


def fipy_rows(mesh, v0, rows, b, dy):
    """The field's march as FiPy solves it row by row (its matrix built and factorised at
    every row): the reference the one factorisation must reproduce."""
    from fipy import CellVariable, DiffusionTerm, LinearLUSolver, TransientTerm
    var = CellVariable(mesh=mesh, value=v0, hasOld=True)
    eq = TransientTerm() == DiffusionTerm(coeff=b)
    solver = LinearLUSolver(tolerance=0.0, criterion="unscaled", iterations=1)
    out = [np.array(v0, dtype=float)]
    for _ in range(rows):
        var.updateOld()
        eq.solve(var=var, dt=dy, solver=solver)
        out.append(np.array(var.value))
    return np.array(out)


@pytest.mark.parametrize("cylinder", [False, True])
def test_one_factorisation_is_fipys_own_solve_bit_for_bit(cylinder):
    """50 rows of a silo 30 columns wide (dx, B, dy not round numbers), on a Grid1D and on a
    CylindricalGrid1D: every value equal to FiPy's row-by-row solve, bit for bit."""
    from fipy import CylindricalGrid1D, Grid1D
    nx, dx, b, dy = 30, 0.37, 1.7, 0.29
    mesh = CylindricalGrid1D(nr=nx, dr=dx) if cylinder else Grid1D(nx=nx, dx=dx)
    v0 = kin.outlet_fluxes(nx, dx, 2.0 if cylinder else 5.5, 3.1, 7.0) / dx
    march = kin.ImplicitMarch(mesh, b, dy)
    mine = [v0]
    for _ in range(50):
        mine.append(march.step(mine[-1]))
    ref = fipy_rows(mesh, v0, 50, b, dy)
    assert np.array_equal(np.array(mine), ref)
    assert np.ptp(ref[5]) > 0.1 * ref[5].max()  # a field still spreading: not trivially equal
    assert np.max(np.abs(ref[-1] - ref[5])) > 0.1 * ref[5].max()


def test_a_run_of_cells_has_the_matrix_fipy_builds_for_it():
    """A floor's run of n open cells (n = 1 .. 24 of 24): the whole row's FiPy matrix cut to n
    cells is the matrix FiPy builds on a Grid1D of n cells, bit for bit, and its march
    FiPy's solve."""
    from fipy import Grid1D
    n_all, dx, b, dy = 24, 0.3, 1.7, 0.37
    whole = kin.ImplicitMarch(Grid1D(nx=n_all, dx=dx), b, dy)
    rng = np.random.default_rng(1)
    for n in range(1, n_all + 1):
        cut, own = whole.run_of(n), kin.ImplicitMarch(Grid1D(nx=n, dx=dx), b, dy)
        assert np.array_equal(cut.matrix.toarray(), own.matrix.toarray()), n
        assert np.array_equal(cut.volumes, own.volumes), n
        v = rng.random(n)
        assert np.array_equal(cut.step(v), fipy_rows(Grid1D(nx=n, dx=dx), v, 1, b, dy)[1]), n


def exact_bounds(m1, m2):
    """Each column's highest cell holding anything (a volume other than exactly 0), plus 1."""
    held = (m1 != 0) | (m2 != 0)
    return np.array([np.flatnonzero(held[:, i]).max() + 1 if held[:, i].any() else 0
                     for i in range(m1.shape[1])])


def test_the_bounds_of_what_the_columns_hold_are_exact():
    """``occupied_rows`` from nothing, and ``bounds_after_sweep`` after grains moved at most
    one cell across and one up (what a step's two sweeps can do), give each column's
    highest holding cell + 1 and their largest, also for a cell holding -0.0 only (empty)
    or a round-off volume."""
    rng = np.random.default_rng(2)
    ny, nx = 12, 7
    for _ in range(300):
        m1, m2 = np.zeros((ny, nx)), np.zeros((ny, nx))
        tops = rng.integers(0, ny, nx)
        for i, t in enumerate(tops):
            m1[:t, i] = rng.random(t)
            if t and rng.random() < 0.5:
                m2[t - 1, i] = rng.choice([1e-300, -1e-15, -0.0])
        lim = np.zeros(nx + 1, dtype=np.int64)
        want = exact_bounds(m1, m2)
        assert bounds.occupied_rows(m1, m2, lim) == want.max()
        assert np.array_equal(lim[1:], want) and lim[0] == want.max()
        for i in range(nx):  # move grains one cell across and one up, from any holding cell
            if want[i] and rng.random() < 0.5:
                j = want[i] - 1
                k = min(max(i + int(rng.integers(-1, 2)), 0), nx - 1)
                m1[min(j + 1, ny - 1), k] += 0.1
            if want[i] and rng.random() < 0.3:  # and empty some tops
                m1[want[i] - 1, i] = m2[want[i] - 1, i] = 0.0
        got = bounds.bounds_after_sweep(m1, m2, lim, np.zeros(nx, dtype=np.int64))
        want = exact_bounds(m1, m2)
        assert np.array_equal(lim[1:], want) and got == lim[0] == want.max()


NX, DX, DY = 40, 1.0, 0.5


def heap(ny, pad=0):
    """A heap whose peak (at the right wall) fills the top row of an (ny, NX) grid, layered
    in composition, with ``pad`` empty rows above; each species' volume, (ny + pad, NX)."""
    y = (np.arange(ny) + 0.5) * DY
    x = (np.arange(NX) + 0.5) * DX
    top = 0.55 * ny * DY + 0.45 * ny * DY * (x / x[-1]) ** 2
    fill = np.clip((top[None, :] - (y[:, None] - DY / 2)) / DY, 0, 1) * DX * DY
    phi = 0.5 + 0.45 * np.sign(np.sin(y[:, None] / 1.3))  # layers
    m1, m2 = fill * phi, fill * (1 - phi)
    return (np.vstack([m1, np.zeros((pad, NX))]), np.vstack([m2, np.zeros((pad, NX))]))


@pytest.mark.parametrize("kw", [dict(mixture=presets.case_c()), dict(repose_angle=30.0),
                                dict(mixture=presets.case_c(), axisymmetric=True)],
                         ids=["surface_flow", "slides", "rings"])
def test_empty_rows_above_the_deposit_change_nothing(kw):
    """The same deposit in a grid whose top row it fills (no row to skip while the peak
    holds it: every loop visits every row) and under 30 empty rows: the same outlet record,
    cells and rolling layers, bit for bit, over 600 steps of the surface flow, the slides
    or the rings' surface flow; each species conserved to 1e-12."""
    ny = 24
    runs = []
    for pad in (0, 30):
        m1, m2 = heap(ny, pad)
        if kw.get("axisymmetric"):
            areas = np.pi * ((np.arange(1, NX + 1) * DX) ** 2 - (np.arange(NX) * DX) ** 2)
            m1, m2 = m1 * areas / DX, m2 * areas / DX
        m = Discharge(m1, m2, DX, DY, outlet_width=6.0, rate=6.0, kinematic_b=2.0,
                      until=1e9, records=50, **kw)
        m.advance(1e9, max_steps=600)
        runs.append(m)
        for sp in m.mass_balance().values():
            assert abs(sp["relative_residual"]) < 1e-12
    a, b = runs
    assert a.steps == b.steps == 600 and a.t == b.t
    assert np.array_equal(a.records, b.records)
    assert np.array_equal(a.m1, b.m1[:ny]) and np.array_equal(a.m2, b.m2[:ny])
    assert not b.m1[ny:].any() and not b.m2[ny:].any()
    assert np.array_equal(a.R1, b.R1) and np.array_equal(a.R2, b.R2)
    assert a.discharged_fraction > 0.02  # something left
    if "mixture" in kw:
        assert a.R1.sum() + a.R2.sum() > 0  # grains rolled
