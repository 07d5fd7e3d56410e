"""The laboratory cell's faster stepping, frames and checkpoints keep every bit (issue 18).

What made them faster, each held to the numbers of the code it replaced:

- one pass for the downhill angle and the fast step's limit
  (:func:`fipy_granular.numerics.kernel.angle_and_fast_limit`) against
  :func:`~fipy_granular.numerics.kernel.downhill_angle` and
  :func:`~fipy_granular.numerics.stepping.fast_dt`;
- the deposit's four books of a cell side by side in memory: whole fills stepped by the
  model against the step composed of the documented kernels on separate arrays;
- the frames' arrays in one compiled pass (``Deposit.fields``) against numpy's formulas;
- the checkpoint built in one buffer and compared with what is read back.
"""

import errno
import io
import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.physics import presets
import fipy_granular.io.atomic as atomic_mod
import fipy_granular.io.checkpoint as ckpt_mod
from fipy_granular.errors import WriteError
from fipy_granular.io.checkpoint import load_checkpoint, save_checkpoint
from fipy_granular.numerics.deposit import Deposit, exchange_all, layer_composition
from fipy_granular.numerics.kernel import (angle_and_fast_limit, downhill_angle,
                                           exact_exchange, update_surface)
from fipy_granular.numerics.stepping import THETA_MAX, end_step, fast_dt, land_on


def same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def surfaces(rng):
    """Surfaces with what a fill meets: a heap on a flat floor (zero slopes ahead of the
    toe), peaks and dips, tiny heights at the toe, and rolling layers with zeros."""
    n = 64
    x = np.arange(n, dtype=float)
    for _ in range(12):
        h = np.maximum(0.0, 0.8 * (x - rng.uniform(0, n))) + rng.normal(0, 0.3, n) * (
            rng.random(n) < 0.4)
        h[rng.random(n) < 0.2] = 0.0
        h[: rng.integers(0, 8)] = 1e-300 * rng.random()
        R = rng.uniform(0, 2.0, (2, n)) * (rng.random((2, n)) < 0.7)
        yield np.maximum(h, 0.0), R[0].copy(), R[1].copy()


@pytest.mark.parametrize("dx", [1.0, 0.5, 4.0, 0.3, 2.0 / 3.0])
@pytest.mark.parametrize("small_angle", [False, True])
def test_angle_and_limit_are_those_of_the_two_kernels(dx, small_angle):
    """Angles and step limit bit for bit those of downhill_angle and fast_dt, with dx a power
    of two (the slopes multiplied by 1/dx) or not, the uphill limit binding or not."""
    rng = np.random.default_rng(18)
    met_peak = met_uphill = False
    for h, R1, R2 in surfaces(rng):
        h = h * dx
        for scale in (0.1, 1.0, 3.0):  # thin layers: the outflow limit; thick: the uphill
            r1, r2 = R1 * scale, R2 * scale
            want_theta = downhill_angle(h, dx, small_angle, np.empty(h.size))
            want = fast_dt(h, r1, r2, dx, 1.0, 1.0, 1.0, 0.8, small_angle)
            theta = np.full(h.size, -7.0)
            got = angle_and_fast_limit(h, r1, r2, dx, 1.0, 1.0, 1.0, 0.8, small_angle, theta)
            assert same_bits(theta, want_theta)
            assert same_bits(got, want), (got, want)
            met_uphill |= want < (1.0 - 1e-6) * dx / 2
            met_peak |= math.isclose(want, 0.5 * dx * (1 - 1e-6), rel_tol=1e-15)
    assert met_peak and met_uphill  # both limits were exercised


def reference_steps(silo, steps, t_end):
    """``steps`` fast steps of a silo (constant feed, paper's law) composed of the documented
    kernels, on C-contiguous copies of its books: the step as it was before issue 18."""
    d, mix, n = silo.deposit, silo.mixture, silo.nx
    h, R1, R2 = silo.h.copy(), silo.R1.copy(), silo.R2.copy()
    l1, l2, lt, colvol, top = (a.copy() for a in (d.layer1, d.layer2, d.layert, d.colvol,
                                                  d.top))
    v1, v2, ts, cap = (np.ascontiguousarray(a).copy() for a in (d.vol1, d.vol2, d.tsum, d.cap))
    theta, phi, q1, q2, G1, G2 = (np.empty(n) for _ in range(6))
    work = np.empty(2 * (n + 1))
    J1, J2 = silo.feed
    t = silo.t
    for _ in range(steps):
        downhill_angle(h, silo.dx, False, theta)
        layer_composition(l1, l2, v1, v2, top, 0.0, R1, R2, phi)
        dt = land_on(t, fast_dt(h, R1, R2, silo.dx, mix.v, mix.gamma, 1.0, 0.8, False), t_end)
        exact_exchange(h, theta, phi, R1, R2, silo._table, THETA_MAX, mix.lam, dt, silo.dx,
                       mix.v, J1, J2, q1, q2)
        assert exchange_all(q1, q2, t + dt, d.layer_volume, l1, l2, lt, v1, v2, ts, cap, colvol,
                            top, G1, G2) == -1
        G1 /= dt * silo.dx
        G2 /= dt * silo.dx
        update_surface(h, R1, R2, G1, G2, dt, silo.dx, mix.v, J1, J2, work)
        t, bad = end_step(h, R1, R2, t, dt, t_end)
        assert bad == -1
    return dict(h=h, R1=R1, R2=R2, t=t, layer1=l1, layer2=l2, layert=lt, colvol=colvol,
                top=top, vol1=v1, vol2=v2, tsum=ts)


@pytest.mark.parametrize("length, nx", [(40.0, 40), (29.0, 40)])  # dx = 1 and dx = 0.725
def test_fills_step_as_the_documented_kernels(length, nx):
    """A stratifying fill stepped by the model (one pass for angle and limit, the books side
    by side) keeps every bit of the step composed of the kernels: through the heap's growth
    from the pour point, its toe reaching the wall, and the rise."""
    mix = presets.stratification()
    silo = fg.Silo(mix, length=length, nx=nx, height=150.0, ny=150, feed=(0.5, 0.5))
    t_end = 1e9
    for steps in (300, 1500, 1500):
        want = reference_steps(silo, steps, t_end)
        assert silo.advance(t_end, max_steps=steps) == steps
        got = silo.state()
        for k, a in want.items():
            assert same_bits(got[k], a), k
    assert np.all(silo.R1 + silo.R2 > 0)  # the layer rolls to the wall by now
    assert silo.mass_balance()["species1"]["relative_residual"] < 1e-12


def numpy_fields(d):
    """``Deposit.fields`` as it was computed before (numpy, on copies)."""
    from fipy_granular.numerics.columns import _push
    v1, v2, ts = (np.ascontiguousarray(a).copy() for a in (d.vol1, d.vol2, d.tsum))
    colvol, top = d.colvol.copy(), d.top.copy()
    for i in range(d.nx):
        _push(i, d.layer1[i], d.layer2[i], d.layert[i], v1, v2, ts, d.cap, colvol, top)
    tot = v1 + v2
    with np.errstate(invalid="ignore", divide="ignore"):
        occupied = tot > 1e-9 * d.dx * d.dy
        phi1 = np.where(occupied, v1 / np.where(occupied, tot, 1.0), np.nan)
        t_laid = np.where(occupied, ts / np.where(occupied, tot, 1.0), np.nan)
        fill = np.where(d.cap > 0, tot / (d.dx * d.dy), np.nan)
    return dict(phi1=phi1, phi2=1.0 - phi1, fill=fill, t_laid=t_laid, volume1=v1, volume2=v2,
                floor=1.0 - d.cap / (d.dx * d.dy))


def test_books_side_by_side_and_fields_as_before():
    """The four books of a cell share 32 aligned bytes of one block; the frames' arrays
    (one compiled pass) are numpy's formulas bit for bit, NaN where empty or in the floor."""
    floor = np.linspace(0.0, 3.3, 30)
    d = Deposit(30.0, 30, 20.0, 40, floor=floor, surface_layer=1.0)
    d.lay_initial(np.linspace(4.0, 0.0, 30), 0.3, t=1.0)
    base = d.vol1.ctypes.data
    assert base % 32 == 0 and d.vol1.strides == (30 * 32, 32)
    for k, a in enumerate((d.vol2, d.tsum, d.cap)):
        assert a.ctypes.data == base + 8 * (k + 1) and a.strides == d.vol1.strides
    rng = np.random.default_rng(3)
    out1, out2 = np.empty(30), np.empty(30)
    for step in range(40):  # lay and erode
        q1, q2 = rng.normal(-0.05, 0.3, (2, 30))
        assert exchange_all(q1, q2, 2.0 + step, d.layer_volume, *d.arrays(), out1, out2) == -1
    want = numpy_fields(d)
    got = d.fields()
    assert set(got) == set(want)
    for k in want:
        assert same_bits(got[k], want[k]), k
    assert np.isnan(got["phi1"]).any() and np.isnan(got["fill"]).any()
    assert same_bits(d.volume1, want["volume1"])
    # the totals of separate C arrays (numpy's pairwise sum in that order)
    assert d.totals() == (float(np.array(d.vol1).sum() + d.layer1.sum()),
                          float(np.array(d.vol2).sum() + d.layer2.sum()))


def lab_like_state():
    rng = np.random.default_rng(7)
    vol = np.zeros((300, 200))
    vol[:120] = rng.random((120, 200))
    return dict(h=rng.random(200), R1=rng.random(200), t=12.5, steps=77,
                vol1=vol, vol2=vol[::-1].copy(), top=rng.integers(0, 300, 200))


def test_checkpoint_is_the_npz_numpy_writes(tmp_path):
    """The checkpoint built in one buffer holds what ``np.savez`` holds: the same members,
    dtypes, shapes and bytes (``np.load`` and :func:`load_checkpoint` read it)."""
    state = lab_like_state()
    meta = {"frames": [0.0, 1.5], "complete": False}
    save_checkpoint(tmp_path / "c.npz", state, meta)
    buf = io.BytesIO()
    np.savez(buf, _meta=np.array(__import__("json").dumps(meta)), **state)
    buf.seek(0)
    with np.load(tmp_path / "c.npz") as got, np.load(buf) as want:
        assert sorted(got.files) == sorted(want.files)
        for k in want.files:
            assert same_bits(got[k], want[k]), k
    back, m = load_checkpoint(tmp_path / "c.npz")
    assert m == meta and back["t"] == 12.5 and back["steps"] == 77
    assert same_bits(back["vol2"], state["vol2"])


def test_checkpoint_read_back_byte_for_byte(tmp_path, monkeypatch):
    """A checkpoint whose file does not read back as written (one byte changed on its way)
    is refused in one line and the previous checkpoint kept."""
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, lab_like_state(), {"n": 1})
    real = atomic_mod.os.write

    def flips_a_byte(fd, data):
        data = bytearray(data)
        data[len(data) // 2] ^= 1
        return real(fd, bytes(data))

    monkeypatch.setattr(atomic_mod.os, "write", flips_a_byte)
    with pytest.raises(WriteError) as exc:
        save_checkpoint(path, lab_like_state(), {"n": 2})
    text = str(exc.value)
    assert "\n" not in text and "differs from what was written" in text
    monkeypatch.undo()
    assert load_checkpoint(path)[1] == {"n": 1}


def test_checkpoint_write_failure_is_one_line(tmp_path, monkeypatch):
    """ENOSPC while the one-buffer checkpoint is written: one line naming it."""
    path = tmp_path / "checkpoint.npz"

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic_mod.os, "write", full)
    with pytest.raises(WriteError, match="checkpoint.npz.*ENOSPC"):
        save_checkpoint(path, lab_like_state(), {"n": 1})
    assert not path.exists()
    assert ckpt_mod._Preallocated(8).tell() == 0
