"""The discharge's fast paths compute what the plain ones do, bit for bit (docs/model.md,
section 5.4): the kinematic field's one factorisation against FiPy's own solve of every row,
and the step's loops over the rows that hold grains against a grid with no empty row."""

import numpy as np
import pytest

from fipy_granular.geometries.discharge import kernels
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


def test_the_bound_of_the_occupied_rows_is_exact():
    """``occupied_rows``: from any starting bound at or below the truth (the rows added
    above it contiguous, as a push or the advection leaves them) or above it, the number
    of rows holding anything, also for a row holding a single -0.0 or a round-off volume."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        ny, nx = 12, 7
        m1, m2 = np.zeros((ny, nx)), np.zeros((ny, nx))
        top = int(rng.integers(0, ny + 1))
        if top:
            m1[:top - 1] = rng.random((top - 1, nx))
            m2[top - 1, int(rng.integers(nx))] = rng.choice([1e-300, -1e-15, 0.3])
        lim = np.array([int(rng.integers(max(top - 3, 0), ny + 1))], dtype=np.int64)
        assert kernels.occupied_rows(m1, m2, lim) == top and lim[0] == top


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
