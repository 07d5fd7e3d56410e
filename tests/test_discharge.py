"""The discharge of a finished 2-D fill (docs/model.md, section 5.4): each test against an
exact result or a conservation law."""

import copy
import json
import math
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fipy_granular.cli import main
from fipy_granular.geometries.discharge import kinematic as kin
from fipy_granular.geometries.discharge import kernels, loop
from fipy_granular.geometries.discharge.model import Discharge
from fipy_granular.geometries.discharge.reference import advect_reference
from fipy_granular.io import load_checkpoint, read_pvd
from fipy_granular.run.job import run_job

FILL = {"silo": {"length": 40.0, "nx": 80},
        "run": {"rise": 20.0, "frames": 4, "vtk": False, "pictures": False}}


@pytest.fixture(scope="module")
def fill(tmp_path_factory):
    """A finished stratifying fill of a silo 40 d wide, 20 d of rise (about 1 s)."""
    out = tmp_path_factory.mktemp("fill") / "run"
    metrics = run_job(FILL, output=out, quiet=True)
    return out, metrics


#: the discharge the command line makes of the fill (outlet 6 d: slow enough to interrupt)
REF_OPTS = ["--outlet-width", "6", "--quiet"]


@pytest.fixture(scope="module")
def ref_discharge(fill, tmp_path_factory):
    """``fipy-granular discharge FILL -o REF --outlet-width 6`` run to its end, in process
    (about 5 s: the kinematic field, 41 frames, the picture), and the fill's listing before
    it; read by the conservation test and by the signal test (its uninterrupted run)."""
    fill_dir = fill[0]
    before = listing(fill_dir)
    ref = tmp_path_factory.mktemp("ref") / "ref"
    assert main(["discharge", str(fill_dir), "-o", str(ref), *REF_OPTS]) == 0
    return ref, before


def listing(path):
    """Names, sizes and modification times of everything in a directory (is it untouched?)."""
    return sorted((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in path.iterdir())


def slab(nx=80, ny=64, dx=0.5, dy=0.5, height=30.0):
    """The cell volume and the fill of a flat-topped bed ``height`` high, (ny, nx)."""
    y = (np.arange(ny) + 0.5) * dy
    fill = np.clip((height - (y - dy / 2)) / dy, 0, 1)[:, None] * np.ones(nx)
    return dx * dy, fill, (np.arange(nx) + 0.5) * dx, y


# ---------------------------------------------------------------- the velocity field
def test_velocity_far_from_the_walls_is_the_point_outlet_solution():
    """v = Q / sqrt(4 pi B z) exp(-x^2 / (4 B z)), within 1%.

    Region: heights 40-60 d above a 2 d outlet, |x| <= 2 sigma (sigma^2 = 2 B z).  There the
    scheme's error is that of implicit Euler in z, whose kernel has the fourth cumulant
    12 B^2 z dy: a relative error 0.375 (dy / z) |He_4(x / sigma)| / 3 <= 0.8% at z = 40 d,
    x = 2 sigma (0.5% at the centre); the top hat's variance D^2/12 adds 0.2%.  The walls
    are 100 d away, 6.5 sigma at z = 60 d: their images weigh less than 1e-20."""
    L, nx, dy, B, Q, D = 200.0, 400, 0.5, 2.0, 1.0, 2.0
    f = kin.kinematic_field(nx, L / nx, 120, dy, B, L / 2, D, Q)
    x = (np.arange(nx) + 0.5) * L / nx - L / 2
    worst = 0.0
    for j in range(80, 121, 10):
        z = j * dy
        near = np.abs(x) <= 2 * math.sqrt(2 * B * z)
        exact = kin.point_outlet_solution(x[near], z, Q, B)
        worst = max(worst, float(np.max(np.abs(f.v_faces[j][near] / exact - 1))))
    assert worst < 0.01, worst
    assert worst > 1e-4  # the scheme's own error is there: the comparison is not vacuous


def test_velocity_between_walls_is_the_cosine_series_and_converges_at_first_order():
    """Against the walls' exact solution (the cosine series) from 20 d up: within 1% at
    dy = 0.5 d (measured 0.9% at 20 d), and halving dy halves the error (implicit Euler in z
    is first order); against the scheme's own exact modal solution, to round-off."""
    L, nx, B, Q, D, c = 40.0, 80, 2.0, 5.0, 4.0, 10.0  # an outlet off the centre
    x = (np.arange(nx) + 0.5) * L / nx
    errors = []
    for dy in (0.5, 0.25):
        f = kin.kinematic_field(nx, L / nx, int(40 / dy), dy, B, c, D, Q)
        err = 0.0
        for z in (20.0, 30.0, 40.0):
            j = int(round(z / dy))
            exact = kin.cosine_series_solution(x, z, L, c, D, Q, B)
            err = max(err, float(np.max(np.abs(f.v_faces[j] - exact)) / exact.max()))
            discrete = kin.discrete_solution(nx, L / nx, dy, j, B, c, D, Q)
            assert np.max(np.abs(f.v_faces[j] - discrete)) < 1e-12 * discrete.max()
        errors.append(err)
    assert errors[0] < 0.01, errors
    assert 0.4 < errors[1] / errors[0] < 0.6, errors


def test_every_section_carries_q_and_every_cell_is_divergence_free():
    L, nx, ny, dy, B, Q = 40.0, 80, 100, 0.5, 2.0, 26.0
    f = kin.kinematic_field(nx, L / nx, ny, dy, B, 20.0, 10.0, Q)
    # the flux through every horizontal section is Q (1e-10: round-off of sums of 80)
    assert np.max(np.abs(f.W.sum(axis=1) / Q - 1)) < 1e-10
    # every cell's net outflow vanishes to 1e-12 of Q (the horizontal fluxes are built from
    # continuity; round-off of cumulative sums of 80 terms, 1e-14)
    assert np.max(np.abs(f.divergence())) < 1e-12 * Q
    # and they are the kinematic model's u = B dv/dx on the row's upper face (1e-12 of max)
    ub = B * dy * np.diff(f.v_faces[1:], axis=1) / (L / nx)
    assert np.max(np.abs(f.U[:, 1:-1] - ub)) < 1e-12 * np.max(np.abs(ub))
    # grains move towards the column above the (centred) outlet: u < 0 right of the centre,
    # u > 0 left of it
    assert np.all(f.U[:, 41:-1] < 0) and np.all(f.U[:, 1:40] > 0)
    assert np.all(f.W >= 0)


def test_beverloo_rate():
    """Q = C sqrt(g) (D - k d)^(3/2) (Beverloo, Leniger and van de Velde 1961, slot form)."""
    assert kin.beverloo_rate(10.0, 1.0) == pytest.approx(1.03 * 8.6 ** 1.5, rel=1e-14)
    assert kin.beverloo_rate(20.0, 0.5, c=0.5, k=2.0, gravity=4.0) == \
        pytest.approx(0.5 * 2.0 * 19.0 ** 1.5, rel=1e-14)
    from fipy_granular.errors import ParameterError
    with pytest.raises(ParameterError, match="outlet_width"):
        kin.beverloo_rate(1.4, 1.0)


# ---------------------------------------------------------------- the scheme
def test_compiled_step_is_the_reference_step_and_conserves():
    """The compiled sweeps against the plain-numpy ones on a heap with a wavy composition
    (both orders of the split), to round-off; each species conserved to 1e-14."""
    nx, ny = 80, 60  # a silo 40 d wide
    dx = dy = 0.5
    f = kin.kinematic_field(nx, dx, ny, dy, 2.0, 20.0, 10.0, 20.0)
    cap = np.full((ny, nx), dx * dy)
    y, x = (np.arange(ny) + 0.5) * dy, (np.arange(nx) + 0.5) * dx
    fill = np.clip((20 + 0.3 * x[None, :] - y[:, None]) / dy + 0.5, 0, 1)
    phi = 0.5 + 0.4 * np.sin(y[:, None] / 2.0) * np.cos(x[None, :] / 5)
    m1, m2 = cap * fill * phi, cap * fill * (1 - phi)
    dt = kernels.stable_dt(f.U, f.W, cap, 0.4)
    for order in (0, 1):
        r1, r2, out = advect_reference(m1, m2, cap, f.U, f.W, dt, order=order)
        a1, a2, o = m1.copy(), m2.copy(), np.zeros(2)
        table, sp = loop.surface_params()
        loop.advance_discharge(a1, a2, cap, f.U, f.W, dt, 0.0, 10 * dt, 1, order, o,
                               (m1 + m2).sum(), dx, -1.0, kernels.LIMITERS["mc"],
                               np.zeros((3, 4)), np.zeros(1, np.int64), 0.0, 100.0, np.zeros(nx),
                               np.zeros(nx), table, sp, np.zeros(0), np.zeros(nx, np.int64),
                               np.zeros(nx))
        assert np.max(np.abs(a1 - r1)) < 1e-15 and np.max(np.abs(a2 - r2)) < 1e-15
        np.testing.assert_allclose(o, out, rtol=1e-13)
        assert abs(a1.sum() + o[0] - m1.sum()) < 1e-14 * m1.sum()
        assert abs(a2.sum() + o[1] - m2.sum()) < 1e-14 * m2.sum()


def test_a_uniform_mixture_discharges_at_its_own_composition():
    """Identical species mixed at phi1 = 0.3 (a heap, funnel flow, slides): every recorded
    outflow has phi1 = 0.3 to 1e-12 (the scheme carries phi, not each species apart)."""
    cap, fill, x, y = slab(height=20.0)
    fill = fill * np.clip((12 + 0.4 * x[None, :] - y[:, None]) / 0.5 + 0.5, 0, 1)
    m = Discharge(0.3 * cap * fill, 0.7 * cap * fill, 0.5, 0.5, outlet_width=8.0, rate=15.0,
                  kinematic_b=2.0, until=40.0, repose_angle=35.0)
    m.advance(40.0)
    table = m.outlet_table()
    assert m.discharged_fraction > 0.5
    assert np.nanmax(np.abs(table[:, 3] - 0.3)) < 1e-12
    dv = np.diff(table[:, 1] + table[:, 2])
    k = dv > 1e-6
    assert np.max(np.abs(np.diff(table[:, 1])[k] / dv[k] - 0.3)) < 1e-12
    phi = m.phi1
    assert np.nanmax(np.abs(phi[m.fill > 1e-6] - 0.3)) < 1e-12


def test_plug_flow_leaves_layer_by_layer():
    """An outlet as wide as the floor: v = Q / L everywhere, the layers leave in order.

    Layers phi1 = 1 (0-10 d), 0 (10-20 d), 0.5 (20-30 d) at v = 1 d per 1/gamma: the
    composition leaving crosses half-way at t = 10 and (0 to 0.5) at t = 20, within a
    quarter grain (what leaves is the floor row's cell, whose centre is dy / 2 = 0.25 d
    above the floor).  The 10-90% width of the crossings is the scheme's smearing: measured
    1.8 d after 10 d of travel and 2.1 d after 20 d (MC limiter, cfl 0.4; upwind: 4.4 and
    6.3 d); asserted below 2.5 d.  Once empty, the silo stays empty."""
    cap, fill, _, y = slab(ny=70, height=30.0)
    layer = np.where(y < 10, 1.0, np.where(y < 20, 0.0, 0.5))[:, None] * np.ones(80)
    m = Discharge(cap * fill * layer, cap * fill * (1 - layer), 0.5, 0.5, outlet_width=40.0,
                  rate=40.0, kinematic_b=2.0, until=45.0, repose_angle=39.0)
    assert m.flow == "plug"
    assert np.max(np.abs(m.field.U)) < 1e-12 and np.max(np.abs(m.field.v - 1.0)) < 1e-12
    m.advance(40.0)
    t, phi = m.outlet_table()[:, 0], m.outlet_table()[:, 3]

    def crossing(level, lo, hi, falling):
        sel = (t > lo) & (t < hi)
        tt, pp = t[sel], phi[sel]
        k = int(np.argmax(pp < level) if falling else np.argmax(pp > level))
        return tt[k - 1] + (level - pp[k - 1]) * (tt[k] - tt[k - 1]) / (pp[k] - pp[k - 1])

    assert abs(crossing(0.5, 5, 15, True) - 10.0) < 0.25
    assert abs(crossing(0.25, 15, 25, False) - 20.0) < 0.25
    width_1 = crossing(0.1, 5, 15, True) - crossing(0.9, 5, 15, True)
    width_2 = crossing(0.45, 15, 25, False) - crossing(0.05, 15, 25, False)
    assert 0.5 < width_1 < 2.5 and 0.5 < width_2 < 2.5, (width_1, width_2)
    # the layers' volumes leave in order: a sharp interface would have let out 40 t of
    # species 1 by t = 10; the smeared one falls short by at most half its width times L
    d1 = m.outlet_table()[:, 1]
    assert 0 < 400.0 - np.interp(10.0, t, d1) < 1.25 * 40.0
    m.advance(45.0)  # the smeared top drains geometrically: empty (1e-9 of the fill) by then
    assert abs(m.discharged1 - 600.0) < 1e-6 and sum(m.remaining()) < 1e-9 * sum(m.filled)
    steps = m.steps
    m.advance(60.0)  # an empty silo: one step straight to the target, nothing changes
    assert m.steps == steps + 1 and abs(m.discharged1 - 600.0) < 1e-6


def test_funnel_flow_follows_the_kinematic_streamlines():
    """A centre outlet 6 d wide under a bed 30 d high: a marked patch leaves (half of it) at
    the kinematic model's travel time from its centre along its streamline
    (:func:`~fipy_granular.geometries.discharge.kinematic.streamline_time`), within 3%
    (measured 0.1-1.5%: the scheme's numerical diffusion spreads a patch, it does not move
    it); the first out come from above the outlet, and the corners of the floor, where v
    vanishes, never leave (their streamline does not reach the outlet)."""
    cap, fill, x, y = slab(height=30.0)
    patches = {"low": (19, 21, 2, 4), "mid": (14, 16, 4, 6), "high": (19, 21, 12, 14),
               "side": (9, 11, 6, 8), "corner": (0, 2, 0, 1)}
    medians, travel = {}, {}
    for name, (x0, x1, z0, z1) in patches.items():
        mark = ((x[None, :] > x0) & (x[None, :] < x1) & (y[:, None] > z0) & (y[:, None] < z1))
        if name == "corner":
            mark |= (x[None, :] > 40 - x1) & (y[:, None] < z1)
        mark = mark.astype(float)
        m = Discharge(cap * fill * mark, cap * fill * (1 - mark), 0.5, 0.5, outlet_width=6.0,
                      rate=10.0, kinematic_b=2.0, until=120.0, repose_angle=39.0)
        m.advance(120.0)
        t, d1 = m.outlet_table()[:, 0], m.outlet_table()[:, 1]
        medians[name] = np.interp(0.5 * m.filled[0], d1, t) if d1[-1] > 0.5 * m.filled[0] \
            else math.inf
        travel[name] = kin.streamline_time(m.field, 0.5 * (x0 + x1), 0.5 * (z0 + z1),
                                           t_max=1e5)[0]
        if name == "corner":
            assert d1[-1] < 1e-3 * m.filled[0] and m.discharged_fraction > 0.6
    assert math.isinf(travel["corner"]) and math.isinf(medians["corner"])
    for name in ("low", "mid", "high", "side"):
        assert abs(medians[name] / travel[name] - 1) < 0.03, (name, medians, travel)
    order = sorted(patches, key=lambda n: medians[n])
    assert order == ["low", "mid", "high", "side", "corner"]


# ---------------------------------------------------------------- runs of a fill
def discharge_cfg(fill_dir, pictures=False, **keys):
    return {"discharge": {"fill": str(fill_dir), **keys},
            "run": {"vtk": False, "pictures": pictures, "frames": 4}}


def test_each_species_is_conserved_over_a_whole_discharge(fill, ref_discharge):
    """filled = discharged + remaining per species to 1e-10 (measured 1e-16), over a run to
    its end (run.fraction = 0.99 at the constant rate); the fill's directory untouched.  The
    run is the command line's (metrics.json, outlet.csv and discharge.png as it wrote them)."""
    fill_dir, fill_metrics = fill
    out, before = ref_discharge
    m = json.loads((out / "metrics.json").read_text())
    for a, sp in ((1, "species1"), (2, "species2")):
        filled, gone, rem = m[f"filled{a}"], m[f"discharged{a}"], m[f"remaining{a}"]
        assert abs(filled - gone - rem) < 1e-10 * filled
        assert abs(m["mass_balance"][sp]["relative_residual"]) < 1e-10
        # all the fill poured is discharged from: the deposit, its surface layer and the
        # grains still rolling at its end (laid on their column); 1e-12: sums of 14,000 cells
        assert abs(filled - fill_metrics["mass_balance"][sp]["poured"]) < 1e-12 * filled
    assert m["flow"] == "funnel" and 0.5 < m["outlet"]["discharged_fraction"] <= 0.99
    assert listing(fill_dir) == before
    rows = (out / "outlet.csv").read_text().splitlines()
    assert rows[0] == "t,discharged1,discharged2,phi1_out" and len(rows) == 402
    last = [float(v) for v in rows[-1].split(",")]
    assert last[1] == m["discharged1"] and last[2] == m["discharged2"] and last[0] == m["t"]
    assert (out / "discharge.png").stat().st_size > 0


def test_pausing_after_any_number_of_steps_changes_nothing(fill):
    """Chunks of 37 steps, each ending in a state() and a restore() into another model (a
    checkpoint and a resume): the same steps, the same arrays, bit for bit."""
    from fipy_granular.config.api import build, resolve
    from fipy_granular.errors import CheckpointError
    cfg = resolve(discharge_cfg(fill[0], outlet_width=8.0))
    a, plan = build(cfg)
    # b and c: copies of the model as built, taken before it steps (building one solves the
    # kinematic field of the fill's 172 rows again: 1.5 s on a loaded machine)
    b, c = copy.deepcopy(a), copy.deepcopy(a)
    a.advance(plan["until"])
    while b.t < plan["until"]:
        b.advance(plan["until"], max_steps=37)
        c.restore(b.state())
        b, c = c, b
    want, got = a.state(), b.state()
    assert got["steps"] == want["steps"] > 100
    for k in want:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)
    bad = a.state()
    bad["m1"][-1, 0] += 0.1  # grains from nowhere (in the empty top row)
    with pytest.raises(CheckpointError, match="not conserved"):
        c.restore(bad)


@pytest.mark.parametrize("args, key", [
    (["--outlet-width", "60"], "discharge.outlet_width = 60.0: an outlet wider than the silo"),
    (["--outlet-width", "1"], "discharge.outlet_width = 1.0: must exceed beverloo_k"),
    (["--kinematic-b", "0"], "discharge.kinematic_b = 0.0"),
    (["--kinematic-b", "-2"], "discharge.kinematic_b = -2.0"),
    (["--rate", "-1"], "discharge.rate = -1.0")])
def test_bad_discharge_options_are_one_line_and_status_2(fill, tmp_path, capsys, args, key):
    fill_dir = fill[0]
    before = listing(fill_dir)
    out = tmp_path / "o"
    assert main(["discharge", str(fill_dir), "-o", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err, err
    assert not out.exists() and listing(fill_dir) == before


def test_an_outlet_off_the_floor_is_refused(fill, tmp_path, capsys):
    fill_dir = fill[0]
    for x in (3.0, 36.0, -1.0):
        cfg = tmp_path / "d.toml"
        cfg.write_text(f'[discharge]\nfill = "{fill_dir}"\noutlet_x = {x}\n')
        assert main(["run", str(cfg), "-o", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "discharge.outlet_x" in err and \
            "off the floor" in err, err
    assert not (tmp_path / "o").exists()


def test_an_unfinished_or_foreign_fill_is_refused_a_sloped_one_discharged(fill, tmp_path,
                                                                           capsys):
    from fipy_granular.io.checkpoint import save_checkpoint
    fill_dir = fill[0]
    unfinished = tmp_path / "unfinished"
    shutil.copytree(fill_dir, unfinished)
    state, meta = load_checkpoint(unfinished / "checkpoint.npz")
    save_checkpoint(unfinished / "checkpoint.npz", state, {**meta, "complete": False})
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("not a run\n")
    sloped = tmp_path / "sloped"
    run_job({"silo": {"length": 12.0, "nx": 24, "geometry": "inclined"},  # 52 rows of 24
             "run": {"rise": 2.0, "frames": 1, "vtk": False, "pictures": False}},
            output=sloped, quiet=True)
    out = tmp_path / "o"
    cases = ((unfinished, "has not finished"),
             (foreign, "not the output directory of a finished fill"),
             (tmp_path / "nowhere", "no such directory"))
    for where, words in cases:
        before = listing(where) if where.exists() else None
        assert main(["discharge", str(where), "-o", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "discharge.fill = " in err and words in err, err
        assert not out.exists()
        assert (listing(where) if where.exists() else None) == before
    # a floor that is not flat: the kinematic model above it, the outlet at its lowest point
    assert main(["discharge", str(sloped), "-o", str(tmp_path / "s"), "--quiet",
                 "--outlet-width", "4"]) == 0
    m = json.loads((tmp_path / "s" / "metrics.json").read_text())
    assert m["flow"] in ("mass", "funnel")
    assert abs(m["mass_balance"]["species1"]["relative_residual"]) < 1e-10
    # nor is a discharge written into the fill's own directory
    assert main(["discharge", str(fill_dir), "-o", str(fill_dir / "out")]) == 2
    assert "never writes into the fill's directory" in capsys.readouterr().err
    assert not (fill_dir / "out").exists()


def test_a_discharge_interrupted_by_a_signal_resumes_bit_for_bit(fill, ref_discharge, tmp_path,
                                                                capsys):
    """The command line: SIGTERM writes a checkpoint (status 130), --resume finishes it, and
    outlet.csv, the series and every checkpoint array equal an uninterrupted run's."""
    fill_dir = fill[0]
    ref, before = ref_discharge
    out = tmp_path / "out"
    opts = REF_OPTS  # a slower discharge: time to interrupt it
    for name in ("config.toml", "checkpoint.npz", "metrics.json", "outlet.csv",
                 "discharge.png", "deposit.pvd", "surface.pvd"):
        assert (ref / name).stat().st_size > 0, name
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "discharge", str(fill_dir),
                             "-o", str(out), *opts], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:
            if len(read_pvd(out / "deposit.pvd")) >= 4:
                break
        except Exception:  # noqa: BLE001 - not written yet
            pass
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err, err
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert not meta["complete"] and 0 < state["t"]
    assert main(["discharge", str(fill_dir), "-o", str(out), "--resume", *opts]) == 0
    assert (out / "outlet.csv").read_bytes() == (ref / "outlet.csv").read_bytes()
    a, b = load_checkpoint(out / "checkpoint.npz")[0], load_checkpoint(ref / "checkpoint.npz")[0]
    for k in b:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert read_pvd(out / "deposit.pvd") == read_pvd(ref / "deposit.pvd")
    m = json.loads((ref / "metrics.json").read_text())
    assert m["steps"] == int(b["steps"]) and m["flow"] == "funnel"
    assert listing(fill_dir) == before
    capsys.readouterr()
    assert main(["info", str(ref)]) == 0
    assert "outlet: D = 6 d" in capsys.readouterr().out


def test_a_discharge_never_replaces_or_enters_its_fill(tmp_path, capsys):
    """From a new user's trial: a [discharge] config (not the subcommand) could write into its
    fill's directory, and with the default output and --overwrite replace the fill itself."""
    fill_dir = tmp_path / "silo-output"
    run_job({"silo": {"length": 40.0, "nx": 80}, "run": {"rise": 20.0, "frames": 2,
                                                        "vtk": False, "pictures": False}},
            output=fill_dir, quiet=True)
    before = listing(fill_dir)
    cfg = tmp_path / "d.toml"
    cfg.write_text(f'[discharge]\nfill = "{fill_dir}"\n')
    for out in (fill_dir, fill_dir / "inside"):
        assert main(["run", str(cfg), "-o", str(out), "--overwrite", "--quiet"]) == 2
        assert "inside the fill's directory" in capsys.readouterr().err
    assert listing(fill_dir) == before


def test_a_discharge_of_a_fill_that_changed_or_of_itself_is_one_line(tmp_path, capsys):
    """A fill re-run after its discharge made `info` report the new fill's mixture, and a
    discharge directory naming itself as its fill ended in a RecursionError traceback."""
    fill_dir, out = tmp_path / "fill", tmp_path / "dis"
    # a silo 12 d wide, 3 d of rise: 52 rows of 24 cells (FILL's: 172 of 80), so each
    # discharge (its field, its 41 frames) costs less than half; what is checked is the
    # bookkeeping of the fill's state, not the flow
    small = {"silo": {"length": 12.0, "nx": 24}, "run": {"rise": 3.0, "frames": 2,
                                                        "vtk": False, "pictures": False}}
    run_job(small, output=fill_dir, quiet=True)
    assert main(["discharge", str(fill_dir), "-o", str(out), "--quiet"]) == 0
    assert main(["discharge", str(fill_dir), "-o", str(out), "--quiet", "--overwrite"]) == 0
    run_job({**small, "mixture": {"preset": "case-b"}}, output=fill_dir, overwrite=True,
            quiet=True)
    capsys.readouterr()
    # the discharge's directory stands alone (its copy of its fill, fill.npz): info reports
    # the fill it discharged, not the new one
    assert main(["info", str(out)]) == 0
    assert "preset 'stratification'" in capsys.readouterr().out
    (out / "fill.npz").unlink()  # without its copy (an older discharge's directory)
    assert main(["info", str(out)]) == 2
    assert "that fill has changed" in capsys.readouterr().err
    selfref = tmp_path / "selfref"
    selfref.mkdir()
    (selfref / "config.toml").write_text(f'[discharge]\nfill = "{selfref}"\n')
    assert main(["info", str(selfref)]) == 2
    err = capsys.readouterr().err
    assert "the output directory of a discharge" in err and "Traceback" not in err
