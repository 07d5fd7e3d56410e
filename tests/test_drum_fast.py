"""The drum's fast stepping (``Drum(stepping="fast")``) against its reference stepping.

docs/model.md, section 5.3, "Fast stepping".  Every reference value is computed here with
``stepping="reference"`` or from the exact steady flux ``q = Omega (c^2 - s^2) / 2``
(tests/test_flow_drum.py's relation at each cell's lower face); the tolerances are those
the silo's and the cylinder's fast stepping are held to (tests/test_stepping.py,
tests/test_cylinder_fast.py): the reference's own tolerance for a steady state, 3% for
what the segregation forms, each species conserved to 1e-10.
"""

import functools
import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.errors import ParameterError
from fipy_granular.geometries.drum.measure import mean_phi1, streaks
from fipy_granular.geometries.drum.model import Drum
from fipy_granular.numerics.stepping import drum_fast_dt

SAME = fg.Mixture.canonical(40.0, 40.0, 40.0, 40.0, x0=0.4, dx12=0.0, lam=0.0)


@functools.lru_cache(maxsize=None)
def _steady(stepping, law="thin"):
    """As tests/test_flow_drum.py: radius 20 d, n = 80, 4 rotations from the steady layer."""
    d = Drum(SAME, 20.0, fill=0.5, omega=0.008 if law == "thin" else 0.004, n=80, law=law,
             stepping=stepping)
    d.run(rotations=4)
    return d


def _exact_at_lower_faces(d):
    q = d.omega * (d.c ** 2 - (d.s - 0.5 * d.ds) ** 2) / 2.0
    return np.sqrt(2.0 * q / d.flow.shear_rate) if d.flow.thick else q / d.mixture.v


# ------------------------------------------------------------------ the step
def test_the_fast_step_is_the_outflow_and_uphill_limit():
    """drum_fast_dt against the faces counted one by one on a rough surface."""
    d = Drum(fg.presets.stratification(), 12.0, n=48, stepping="fast")
    d.advance(50.0)
    rng = np.random.default_rng(3)
    h = d.h + 0.4 * rng.standard_normal(d.n)  # peaks, troughs and faces sloping back up
    R1, R2 = d.R1 + 0.01, d.R2 + 0.01
    af = np.r_[d.beta, d.beta + np.arctan(np.diff(h) / d.ds), d.beta]
    dt = drum_fast_dt(h, af, R1, R2, d.ds, 1.0, 1.0, 1.0, 0.4, False, 1.0, 1.0)
    # independently: outflow faces of each cell (face 0 always takes the lowest cell's
    # grains; face k >= 1 takes cell k's where af_k >= 0, cell k-1's otherwise)
    out_lower = np.r_[True, af[1:-1] >= 0]
    out_upper = np.r_[af[1:-1] < 0, False]
    nout = (out_lower.astype(int) + out_upper).max()
    assert nout == 2  # the rough surface has a peak: the limit is tested with its teeth
    theta = np.maximum(np.maximum(af[:-1], -af[1:]), 0.0)
    slope = np.where(theta == af[:-1], np.r_[0.0, np.diff(h)] / d.ds,
                     np.r_[np.diff(h), 0.0] / d.ds)
    speed = np.max((R1 + R2) / (1.0 + np.where(theta > 0, slope, 0.0) ** 2))
    want = (1 - 1e-6) * min(d.ds / nout, 0.4 * d.ds / speed)
    assert dt == pytest.approx(want, rel=1e-12)


# ------------------------------------------------------------------ steady states
@pytest.mark.parametrize("law", ["thin", "thick"])
def test_fast_steady_layer_is_the_exact_one_and_the_reference_one(law):
    """R at the centre and along |s| < 0.8 c within 1% of q / v (thin) or sqrt(2 q / shear)
    (thick), the reference stepping's tolerance, and within 1% of the reference's R.

    Measured (fast): 0.28% and 0.55% at the centre and along (thin), 0.2% and 0.45%
    (thick), against 0.24% and 0.21% for the reference: what differs is a swing of the whole
    layer, +-0.5-0.9% at fast_uphill = 0.4 (+-20% at the silo's 0.8 with the thick law)."""
    ref, fast = _steady("reference", law), _steady("fast", law)
    exact = _exact_at_lower_faces(fast)
    along = np.abs(fast.s - 0.5 * fast.ds) < 0.8 * fast.c
    R = fast.R1 + fast.R2
    c = fast.n // 2
    assert abs(R[c] / exact[c] - 1.0) < 0.01
    assert np.max(np.abs(R[along] / exact[along] - 1.0)) < 0.01
    assert np.max(np.abs(R[along] / (ref.R1 + ref.R2)[along] - 1.0)) < 0.01
    # the reason for it: longer steps (measured 0.50 and 0.40 of the reference's steps)
    assert fast.steps < 0.6 * ref.steps
    for sp in fast.mass_balance().values():
        assert abs(sp["relative_residual"]) < 1e-10


# ------------------------------------------------------------ what segregation forms
def test_fast_radial_core_within_3_percent_of_the_reference():
    """Complete segregation, radius 16 d, n = 64, Omega = 0.012, 5 rotations (the drum's
    acceptance run, tests/test_drum.py): core minus rim phi_1 within 3%.

    Measured: core 0.9992 and rim 0.119 (fast), 0.9996 and 0.0994 (reference), core minus
    rim 0.880 against 0.900 (2.2%); segregation index 0.718 against 0.745 (3.6%: the
    reference's own index moves by 2% when its step is halved, the same way)."""
    runs = {}
    for stepping in ("reference", "fast"):
        d = Drum(fg.presets.complete_segregation(), 16.0, fill=0.5, omega=0.012, n=64,
                 stepping=stepping)
        d.run(rotations=5)
        runs[stepping] = d
    split = {k: mean_phi1(d, 0.0, 0.4 * d.radius) - mean_phi1(d, 0.8 * d.radius)
             for k, d in runs.items()}
    assert split["reference"] > 0.5  # the core formed: the comparison has teeth
    assert split["fast"] == pytest.approx(split["reference"], rel=0.03)
    index = {k: d.segregation_index() for k, d in runs.items()}
    print(f"segregation index: fast {index['fast']:.4f}, reference {index['reference']:.4f}")
    assert index["fast"] == pytest.approx(index["reference"], rel=0.05)
    assert runs["fast"].steps < 0.6 * runs["reference"].steps  # measured 0.47


@pytest.mark.parametrize("omega", [0.004, 0.006])
def test_fast_streaks_are_the_reference_streaks(omega):
    """Stratification, radius 30 d, n = 120, 5 rotations, counted at 0.7 R (docs/model.md,
    section 5.3's table, swing 0.2): the same count with either stepping (measured 3 and 3
    at both rates; at the silo's fast_uphill = 0.8 the fast count was 0 at Omega = 0.004)."""
    counts = {}
    for stepping in ("reference", "fast"):
        d = Drum(fg.presets.stratification(), 30.0, fill=0.5, omega=omega, n=120,
                 stepping=stepping)
        d.run(rotations=5)
        counts[stepping] = streaks(d, min_swing=0.2)["count"]
        for sp in d.mass_balance().values():
            assert abs(sp["relative_residual"]) < 1e-10
    assert counts["reference"] >= 2  # streaks formed
    assert counts["fast"] == counts["reference"]


# ------------------------------------------------------------------ conservation
@pytest.mark.parametrize("flow", [{}, {"law": "thick"},
                                  {"law": "thick", "exchange_depth": 0.3, "stop_angle": 30.0},
                                  {"flow": fg.FlowLaw("thin", stop_angle=30.0, start_angle=34.0,
                                                      percolation_speed=0.05)}],
                         ids=["paper", "thick", "thick-capped-stopping", "percolation-hysteresis"])
def test_fast_conserves_each_species_in_every_law(flow):
    """A segregating mixture, two rotations at the silo's largest steps (fast_cfl =
    fast_uphill = 1): each species' total to 1e-10 (every transfer moves volumes between
    boxes), R never negative, no bed cell left unfilled."""
    d = Drum(fg.presets.complete_segregation(), 12.0, fill=0.5, omega=0.01, n=48,
             stepping="fast", fast_cfl=1.0, fast_uphill=1.0, **flow)
    before = d.totals()
    d.run(rotations=2)
    for a, after in enumerate(d.totals()):
        assert abs(after - before[a]) <= 1e-10 * before[a]
        assert abs(d.mass_balance()[f"species{a + 1}"]["relative_residual"]) <= 1e-10
    assert d.R1.min() >= 0.0 and d.R2.min() >= 0.0
    assert d.segregation_index() > 0.3
    assert d.voids() < 1e-9 * sum(before)


def test_fast_pausing_does_not_change_the_steps():
    a = Drum(fg.presets.stratification(), 12.0, n=48, omega=0.01, stepping="fast")
    b = a.copy()
    a.advance(300.0)
    while b.t < 300.0:
        b.advance(300.0, max_steps=13)
    assert a.steps == b.steps > 50
    for k, v in a.state().items():
        np.testing.assert_array_equal(v, b.state()[k])


# ------------------------------------------------------------ the estimate and the API
@pytest.mark.parametrize("stepping", ["reference", "fast"])
@pytest.mark.parametrize("preset,law", [("complete-segregation", None), ("case-b", None),
                                        ("stratification", "thick")])
def test_the_estimate_is_within_a_factor_1_5_of_the_steps(stepping, preset, law):
    """The dry run's steps (the model's rule at the steady centre layer, over
    DRUM_MEAN_STEP) against a run of the config: within 1.5 times either way (measured
    0.73-1.23 over 36 drums of radius 20-50 d; before, the reference's estimate was up to
    1.7 times low)."""
    from fipy_granular.config import resolve
    from fipy_granular.geometries import geometry_of
    from fipy_granular.geometries.drum import schema
    raw = {"mixture": {"preset": preset}, "drum": {"radius": 20.0, "omega": 0.01},
           "run": {"rotations": 1.0, "frames": 2, "stepping": stepping}}
    if law:
        raw["flow"] = {"law": law}
    cfg = resolve(raw)
    est = schema.estimate(cfg)["steps"]
    model, plan = geometry_of(cfg).build(cfg)
    model.advance(plan["until"])
    assert model.stepping == stepping
    print(f"{stepping} {preset}: {model.steps} steps, estimate {est}")
    assert 1 / 1.5 < model.steps / est < 1.5


def test_a_drum_config_without_stepping_keys_keeps_its_hash_and_the_reference(tmp_path,
                                                                               capsys):
    from fipy_granular.cli import main
    from fipy_granular.config import build, config_hash, resolve
    raw = {"drum": {"radius": 12.0}, "run": {"rotations": 0.1, "frames": 2}}
    cfg = resolve(raw)
    assert not {"stepping", "fast_cfl", "fast_uphill"} & set(cfg["run"])
    model, _ = build(cfg)
    assert model.stepping == "reference"
    fast = resolve({**raw, "run": {**raw["run"], "stepping": "fast"}})
    assert fast["run"]["fast_uphill"] == 0.4 and fast["run"]["fast_cfl"] == 1.0
    assert build(fast)[0].stepping == "fast"
    assert config_hash(fast) != config_hash(cfg)
    for bad, key in (('stepping = "exact"', "run.stepping"),
                     ('stepping = "fast"\nfast_uphill = 1.5', "run.fast_uphill")):
        path = tmp_path / "bad.toml"
        path.write_text(f"[drum]\nradius = 12.0\n[run]\n{bad}\n")
        capsys.readouterr()
        assert main(["run", str(path), "--dry-run"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"error: {key} = ") and "\n" not in err


@pytest.mark.parametrize("bad", [dict(stepping="exact"), dict(fast_cfl=1.5),
                                 dict(fast_cfl=0.0), dict(fast_uphill=2.0),
                                 dict(fast_uphill=math.nan)])
def test_bad_stepping_parameters(bad):
    with pytest.raises(ParameterError) as info:
        Drum(SAME, 10.0, n=40, **bad)
    name = next(iter(bad))
    assert str(info.value).startswith(name) and "\n" not in str(info.value)


def test_the_fast_crossing_moves_the_reference_volumes():
    """_cross_fast (angles reduced by floor, each cell's part inside the bed from the sweep)
    against the reference step's _cross_chord on the same state and sweep: the same volumes
    to round-off, each species' total to round-off."""
    from fipy_granular.geometries.drum.kernels_fast import _cross_fast
    from fipy_granular.geometries.drum.kernels_flow import _cross_chord
    d = Drum(fg.presets.complete_segregation(), 16.0, n=64, omega=0.012)
    d.advance(1.3 * d.period)  # a segregated bed, a rotation that is no multiple of dphi
    a, b = d.copy(), d.copy()
    for dt in (0.05, 0.4, 2.5):  # sweeps of 0.02 to 0.96 of a sector
        for m, cross in ((a, _cross_chord), (b, _cross_fast)):
            cross(m.vol1, m.vol2, m.sub1, m.sub2, m.lay1, m.lay2, m.R1, m.R2, m.a0,
                  m.cell_area, *m._up, *m._dn, m.ds, m.omega * m.t, m.omega * (m.t + dt))
            m.t += dt
    moved = np.abs(d.vol1 - a.vol1).max()
    assert moved > 0.01 * d.cell_area.max()  # the crossing did move grains
    for key in ("vol1", "vol2", "sub1", "sub2", "lay1", "lay2", "R1", "R2"):
        np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=0,
                                   atol=1e-12 * d.cell_area.max(), err_msg=key)
    for x, y in zip(a.totals(), b.totals()):
        assert x == pytest.approx(y, rel=1e-13)
