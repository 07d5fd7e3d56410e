"""Feed schedules (fipy_granular.physics.feed) and the silo fed by them (issue 11 item 4)."""

import math

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular import Silo, presets
from fipy_granular.analysis import layer_measurement
from fipy_granular.errors import ParameterError
from fipy_granular.geometries.silo import model as silo_model
from fipy_granular.physics.feed import Constant, Sine, Square, Table, as_schedule, from_dict

SCHEDULES = [
    Constant(0.6, 0.4),
    Square(0.6, 0.4, 7.0, duty=0.3, low=0.25, phase=0.4),
    Square(0.6, 0.4, 5.0, low=(0.1, 0.3)),
    Sine(0.6, 0.4, 6.0, 0.8, phase=0.1),
    Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2]),
    Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2], interpolation="linear"),
    Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2], repeat=True),
    Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2], interpolation="linear", repeat=True),
]


def quadrature(schedule, t0, t1, pieces_per_unit=20):
    """Independent integral: Gauss-Legendre (10 nodes) on short pieces between breakpoints."""
    nodes, weights = np.polynomial.legendre.leggauss(10)
    cuts = [t0] + list(schedule.breakpoints(t0, t1)) + [t1]
    out = np.zeros(2)
    for a, b in zip(cuts[:-1], cuts[1:]):
        n = max(1, int(math.ceil((b - a) * pieces_per_unit)))
        edges = np.linspace(a, b, n + 1)
        for c, d in zip(edges[:-1], edges[1:]):
            ts = 0.5 * (c + d) + 0.5 * (d - c) * nodes
            out += 0.5 * (d - c) * sum(w * np.array(schedule.rates(t)) for w, t in zip(weights, ts))
    return out


@pytest.mark.parametrize("schedule", SCHEDULES, ids=repr)
def test_total_is_the_integral_of_the_rates(schedule):
    # Gauss-Legendre with 10 nodes is exact for the piecewise-linear schedules between
    # breakpoints and, on pieces 0.05 long, integrates the sine (period 6) to ~1e-16:
    # what is left is round-off of a few hundred terms, hence 1e-12.
    for t0, t1 in ((0.0, 13.3), (3.7, 21.9), (11.0, 11.5)):
        np.testing.assert_allclose(schedule.total(t0, t1), quadrature(schedule, t0, t1),
                                   rtol=1e-12, atol=1e-12)
    # the mean is the integral over whole periods divided by their length (a table that
    # does not repeat: over its rows' span)
    period = getattr(schedule, "period", 1.0)
    span = period if getattr(schedule, "repeat", True) is False else 40 * period
    np.testing.assert_allclose(np.array(schedule.total(0.0, span)) / span,
                               schedule.mean(), rtol=1e-12)
    assert from_dict(schedule.to_dict()) == schedule


def test_square_wave_edges_rates_and_max_rate():
    sq = Square(0.6, 0.4, 10.0, duty=0.3, low=0.5, phase=0.2)
    # high on [(k + 0.2) 10, (k + 0.5) 10): edges 2, 5, 12, 15, ... (exact binary products)
    assert sq.breakpoints(0.0, 25.0) == [2.0, 5.0, 12.0, 15.0, 22.0, 25.0]
    assert sq.breakpoints(2.0, 12.0) == [5.0, 12.0]  # (t0, t1]
    assert sq.rates(2.0) == (0.6, 0.4) and sq.rates(4.999) == (0.6, 0.4)
    assert sq.rates(5.0) == (0.3, 0.2) and sq.rates(1.0) == (0.3, 0.2)
    assert sq.mean() == pytest.approx((0.3 * 0.6 + 0.7 * 0.3, 0.3 * 0.4 + 0.7 * 0.2), rel=1e-15)
    assert sq.max_rate() == pytest.approx(1.0, rel=1e-15)
    assert Sine(0.6, 0.4, 3.0, 0.5).max_rate() == pytest.approx(1.5, rel=1e-15)


def test_table_repeats():
    tab = Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2], repeat=True)
    assert tab.breakpoints(0.0, 12.0) == [2.0, 5.0, 7.0, 10.0, 12.0]
    for t in (0.0, 1.0, 2.0, 4.9):
        assert tab.rates(t + 15.0) == tab.rates(t)
    assert tab.rates(1.0) == (1.0, 0.0) and tab.rates(3.0) == (0.0, 1.0)
    # one period pours 2 * (1, 0) + 3 * (0, 1); four periods and a bit pour four times that
    assert tab.total(0.0, 5.0) == pytest.approx((2.0, 3.0), rel=1e-15)
    assert tab.total(0.0, 21.0) == pytest.approx((9.0, 12.0), rel=1e-14)
    lin = Table([0, 2, 5], [1.0, 0.0, 0.3], [0.0, 1.0, 0.2], interpolation="linear")
    assert lin.rates(1.0) == pytest.approx((0.5, 0.5), rel=1e-15)
    assert lin.rates(50.0) == (0.3, 0.2)  # holds its last row without repeat


@pytest.mark.parametrize("bad, name", [
    (lambda: Square(0.5, 0.5, 0.0), "feed period = 0.0"),
    (lambda: Square(0.5, 0.5, 10.0, duty=1.5), "feed duty = 1.5"),
    (lambda: Square(0.5, 0.5, 10.0, low=2.0), "feed low = 2.0"),
    (lambda: Sine(0.5, 0.5, 10.0, 1.2), "feed amplitude = 1.2"),
    (lambda: Constant(-1.0, 0.5), "feed J1 = -1.0"),
    (lambda: Table([0, 2, 1], [1, 1, 1], [0, 0, 0]), "feed times = "),
    (lambda: Table([0, 1], [1, 1], [0, 0], interpolation="cubic"), "feed interpolation = "),
    (lambda: from_dict({"kind": "triangle"}), "feed kind = 'triangle'"),
    (lambda: as_schedule("fast"), "feed = 'fast'"),
])
def test_bad_schedules_name_the_parameter(bad, name):
    with pytest.raises(ParameterError) as err:
        bad()
    assert str(err.value).startswith(name) and "\n" not in str(err.value)


def small_silo(feed, **kw):
    return Silo(presets.case_b(), 20.0, 40, 50.0, 100, feed=feed, **kw)


def same_state(a, b):
    sa, sb = a.state(), b.state()
    return a.steps == b.steps and all(np.array_equal(sa[k], sb[k]) for k in sa)


@pytest.mark.parametrize("stepping", ["fast", "reference"])
def test_constant_schedule_is_the_pair_bit_for_bit(stepping):
    a = small_silo((0.6, 0.4), stepping=stepping)
    b = small_silo(Constant(0.6, 0.4), stepping=stepping)
    a.advance(120.0)
    b.advance(120.0)
    assert a.steps > 100 and same_state(a, b)
    assert a.mass_balance() == b.mass_balance()


@pytest.mark.parametrize("feed", [Square(0.6, 0.4, 23.0, duty=0.4), Sine(0.6, 0.4, 23.0, 0.9),
                                  Table([0, 5, 13], [1.0, 0.0, 0.3], [0.1, 0.8, 0.2],
                                        interpolation="linear", repeat=True)], ids=repr)
@pytest.mark.parametrize("stepping", ["fast", "reference"])
def test_each_species_is_conserved(feed, stepping):
    # poured = total(0, t) exactly, and each step pours the schedule's exact integral
    # over it, so only round-off is left (~1e-15 here).  A feed taken at the step's
    # start would leave O(dt / period) ~ 1e-3 for the sine at t = 250.3 (not a period's end).
    silo = small_silo(feed, stepping=stepping)
    for t in (50.0, 137.1, 250.3):
        silo.advance(t)
        for species in silo.mass_balance().values():
            assert abs(species["relative_residual"]) < 1e-10
    assert silo.rise_rate == pytest.approx(sum(feed.mean()) / 20.0, rel=1e-15)


@pytest.mark.parametrize("feed", [Sine(0.6, 0.4, 23.0, 0.9, phase=0.3),
                                  Table([0, 5, 13], [1.0, 0.0, 0.3], [0.1, 0.8, 0.2],
                                        interpolation="linear", repeat=True)], ids=repr)
def test_a_step_pours_the_exact_integral_of_the_schedule(feed):
    """The step's influx is the schedule's mean over the step, not its value at the start.

    ``J dt = total(t, t + dt)`` to round-off for steps from 1e-6 to 2
    long; the value at the step's start would be off by ``dJ/dt dt / 2``, i.e. by 1e-2
    and more for the longer steps here (checked, so the comparison can fail).
    """
    silo = small_silo(feed)
    J = np.empty(2)
    for t in (0.0, 3.3, 7.9, 14.2):
        for dt in (1e-6, 0.1, 0.7, 2.0):
            b, fp = silo._piece(t, t + dt)
            assert b == t + dt or b in feed.breakpoints(t, t + dt)
            silo_model._step_rates(fp, t, b - t, J)
            exact = np.array(feed.total(t, b))
            # total() is F(b) - F(t) with F ~ J t < 10: cancellation leaves ~1e-15 absolute
            np.testing.assert_allclose(J * (b - t), exact, rtol=1e-14, atol=1e-14)
            start = np.array(feed.rates(t)) * (b - t)
            if b - t >= 0.7:
                assert np.max(np.abs(start - exact) / np.abs(exact)) > 1e-2


def test_steps_land_exactly_on_square_wave_edges():
    sq = Square(0.6, 0.4, 10.3, duty=0.37, phase=0.21)
    silo = small_silo(sq)
    times = []
    while silo.t < 80.0:
        silo.advance(80.0, max_steps=1)
        times.append(silo.t)
    edges = sq.breakpoints(0.0, 80.0)
    assert len(edges) == 16  # 8 periods of 10.3 with both edges before 80
    assert set(edges) <= set(times)  # exact float equality


def test_chunked_and_resumed_runs_are_bit_identical():
    sq = Square(0.6, 0.4, 10.3, duty=0.37, phase=0.21)  # edges at 2.163, 5.974, 12.463, ...
    one = small_silo(sq)
    one.advance(150.0)
    chunked = small_silo(sq)
    while chunked.t < 150.0:  # pauses after 7 steps: edges fall inside chunks
        chunked.advance(150.0, max_steps=7)
    assert one.steps > 300 and same_state(one, chunked)
    # stopped at a time that is neither an edge nor a step of the run, checkpointed, resumed
    half = small_silo(sq)
    half.advance(61.7)
    resumed = small_silo(sq)
    resumed.restore(half.state())
    resumed.advance(150.0)
    # stopping at 61.7 is a landing the run above does not make (as a frame time would
    # be): the resumed run equals an uninterrupted one that lands there too
    ref = small_silo(sq)
    ref.advance(61.7)
    ref.advance(150.0)
    assert same_state(ref, resumed)


def test_fipy_backend_follows_the_schedule():
    """FiPy terms and the compiled kernel agree to round-off with a square-wave feed."""
    kw = dict(feed=Square(0.5, 0.5, 2.0, duty=0.5, low=0.2), initial="heap", heap_angle=38.0,
              stepping="reference")
    a = Silo(presets.stratification(), 10.0, 20, 20.0, 20, **kw)
    b = Silo(presets.stratification(), 10.0, 20, 20.0, 20, backend="fipy", **kw)
    a.advance(3.5)  # edges at 1, 2 and 3 inside (FiPy: about 40 ms a step)
    b.advance(3.5)
    assert a.steps == b.steps > 30
    for name in ("h", "R1", "R2"):  # as tests/test_silo.py: same discretisation, round-off
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10)
    for species in b.mass_balance().values():
        assert abs(species["relative_residual"]) < 1e-10


def test_repeating_table_equals_the_square_wave_bit_for_bit():
    sq = Square(0.6, 0.4, 8.0)
    tab = Table([0.0, 4.0, 8.0], [0.6, 0.0, 0.0], [0.4, 0.0, 0.0], repeat=True)
    a, b = small_silo(sq), small_silo(tab)
    a.advance(77.0)
    b.advance(77.0)
    assert same_state(a, b)


# --------------------------------------------------------------------------- physics
HIGH = 5.0   # high feed of each species (v d); low = 0, duty 1/2
LENGTH = 40.0


def pulsed_fill(period, constant=False):
    mix = presets.case_b()
    sq = Square(HIGH, HIGH, period)
    height = 40.0 + 1.2 * LENGTH + 10.0
    silo = Silo(mix, LENGTH, 80, height, int(2 * height),
                feed=sq.mean() if constant else sq)
    until = period * round(fg.fill_duration(mix, LENGTH, 40.0, sq) / period)
    silo.advance(until)
    return silo


@pytest.mark.parametrize("period", [32.0, 64.0])
def test_square_wave_feed_lays_layers_one_per_period(period):
    """Case B does not stratify by itself; a pulsed pour lays one layer pair per period.

    The rise per period is w P with w = mean(J_1 + J_2) / L = 0.125: 4 and 8 grains.
    min_swing = 0.005: the constant feed of the same mean finds no layer at all with it
    (below), while the pulsed fills swing by 0.012 to 0.013 in phi_1 (measured; with
    nx = 160: 0.011, and wavelengths 4.0 and 7.7 against 4.0 and 7.8).  The steady
    profile of the 2-D cell does not depend on the flux (w/R = v/x), so the layers come
    from the starts and stops of the flow: they are weak, but they follow the period.
    """
    silo = pulsed_fill(period)
    lay = layer_measurement(silo, min_swing=0.005)
    rise_per_period = silo.rise_rate * period
    assert rise_per_period == pytest.approx(period / 8.0, rel=1e-15)
    assert lay["count"] >= 4
    assert lay["wavelength"] == pytest.approx(rise_per_period, rel=0.10)
    assert 0.005 < lay["swing"] < 0.05
    flat = layer_measurement(pulsed_fill(period, constant=True), min_swing=0.005)
    assert flat["count"] == 0


def test_periodic_feed_example(tmp_path):
    from examples import periodic_feed
    rows = periodic_feed.run(tmp_path, periods=[48.0])
    assert (tmp_path / "periodic_feed.png").stat().st_size > 10000
    pulsed, steady = rows
    # tolerance as above (10 %); measured 5.857 against w P = 6
    assert pulsed["wavelength"] == pytest.approx(pulsed["rise_per_period"], rel=0.10)
    assert steady["layer_pairs"] == 0


def test_a_square_feed_through_the_command_line(tmp_path):
    """[feed] kind = "square" in a config: the run conserves each species; a key of
    another kind of feed is refused."""
    import json

    from fipy_granular.cli import main
    from fipy_granular.io import load_checkpoint
    cfg = tmp_path / "pulsed.toml"
    cfg.write_text('[mixture]\npreset = "case-b"\n[silo]\nlength = 20.0\nnx = 40\n'
                   '[feed]\nkind = "square"\nJ1 = 2.0\nJ2 = 2.0\nperiod = 16.0\n'
                   '[run]\nrise = 6.0\nframes = 7\npictures = false\n')
    out = tmp_path / "out"
    assert main(["run", str(cfg), "-o", str(out), "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    for sp in m["mass_balance"].values():
        assert abs(sp["relative_residual"]) < 1e-10
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["complete"]
    bad = tmp_path / "bad.toml"
    bad.write_text(cfg.read_text().replace("period = 16.0", "period = 16.0\namplitude = 0.5"))
    assert main(["run", str(bad), "-o", str(tmp_path / "o"), "--quiet"]) == 2


# ------------------------------------------------------------------ schedules in lab units
_D = 0.8e-3                      # m: units.grain_size
_V = (9.81 * _D) ** 0.5          # m/s: the default v = sqrt(g d)
_GAMMA = _V / _D                 # 1/s

SQUARE_GRAIN = """
[mixture]
preset = "stratification"
[silo]
length = 30.0
nx = 60
[feed]
kind = "square"
J1 = 1.0
J2 = 0.6
period = 12.0
duty = 0.4
low = 0.25
phase = 0.1
[run]
rise = 6.0
frames = 4
"""

# the same fill in lab units, computed from the grain-unit values with d and v:
# t [s] = t / gamma, J [cm^2/s] = J v d 1e4, L [mm] = L d 1e3
SQUARE_LAB = f"""
[units]
grain_size = "0.8 mm"
[mixture]
preset = "stratification"
[silo]
length = "24 mm"
nx = 60
[feed]
kind = "square"
J1 = "{1.0 * _V * _D * 1e4!r} cm^2/s"
J2 = "{0.6 * _V * _D * 1e6!r} mm^2/s"
period = "{12.0 / _GAMMA!r} s"
duty = 0.4
low = 0.25
phase = 0.1
[run]
rise = "4.8 mm"
frames = 4
"""


def test_a_square_feed_in_lab_units_is_the_same_run(tmp_path):
    import json
    import tomllib

    from fipy_granular.cli import main
    from fipy_granular.config import load, resolve, to_toml
    from fipy_granular.io import load_checkpoint
    a, b = resolve(tomllib.loads(SQUARE_GRAIN)), resolve(tomllib.loads(SQUARE_LAB))
    assert b["units"] and "units" not in a
    for key in ("J1", "J2", "period", "duty", "low", "phase"):
        assert isinstance(b["feed"][key], float), key
        assert b["feed"][key] == pytest.approx(a["feed"][key], rel=1e-12, abs=0.0), key
    for section in ("silo", "run"):
        for key, value in a[section].items():
            if isinstance(value, float):
                assert b[section][key] == pytest.approx(value, rel=1e-12, abs=0.0), key
    # written back with both forms: the grain-unit period, and in the comment seconds
    text = to_toml(b)
    line = next(x for x in text.splitlines() if x.startswith("period = "))
    assert line.startswith(f"period = {b['feed']['period']!r}")
    assert line.endswith(f"(= {12.0 / _GAMMA:.6g} s)")
    again = tmp_path / "again.toml"
    again.write_text(text)
    assert load(again) == b
    # and the runs: the same steps and state
    (tmp_path / "grain.toml").write_text(SQUARE_GRAIN)
    (tmp_path / "lab.toml").write_text(SQUARE_LAB)
    oa, ob = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(tmp_path / "grain.toml"), "-o", str(oa), "--quiet"]) == 0
    assert main(["run", str(tmp_path / "lab.toml"), "-o", str(ob), "--quiet"]) == 0
    sa, sb = load_checkpoint(oa / "checkpoint.npz")[0], load_checkpoint(ob / "checkpoint.npz")[0]
    assert sa["steps"] == sb["steps"]
    for k in ("h", "R1", "R2", "vol1", "vol2"):
        np.testing.assert_allclose(sa[k], sb[k], rtol=0, atol=1e-12)
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (oa, ob))
    for sp in ("species1", "species2"):
        for k in ("poured", "rolling", "deposited"):
            assert mb["mass_balance"][sp][k] == pytest.approx(ma["mass_balance"][sp][k],
                                                              rel=1e-12, abs=0.0), (sp, k)
    assert mb["config_physical"]["feed.period"]["value"] == pytest.approx(12.0 / _GAMMA,
                                                                         rel=1e-12)


def test_a_table_feed_in_lab_units_resolves_to_grain_units():
    from fipy_granular.config import resolve, to_toml
    from fipy_granular.geometries.silo.schema import feed_schedule
    rho, gap = 1500.0, 5e-3
    raw = {"units": {"grain_size": "0.8 mm", "bulk_density": "1500 kg/m^3", "gap": "5 mm"},
           "mixture": {"preset": "stratification"}, "silo": {"length": 30.0, "nx": 60},
           "feed": {"kind": "table", "times": ["0 s", "0.25 s", "600 ms", 90.0],
                    "J1s": ["1 cm^2/s", "40 mm^2/s", 0.5, "0 m^2/s"],
                    "J2s": [0.25, "15 g/s", "0.9 kg/min", 0.5],
                    "interpolation": "linear", "repeat": True},
           "run": {"rise": 6.0, "frames": 2}}
    cfg = resolve(raw)
    f = cfg["feed"]
    # by hand: t_grain = t_s gamma = t_s v / d, J = q / (v d), q = mdot / (rho gap)
    times = [0.0, 0.25 * _V / _D, 0.6 * _V / _D, 90.0]
    J1s = [1e-4 / (_V * _D), 40e-6 / (_V * _D), 0.5, 0.0]
    J2s = [0.25, 0.015 / (rho * gap) / (_V * _D), 0.9 / 60 / (rho * gap) / (_V * _D), 0.5]
    for key, want in (("times", times), ("J1s", J1s), ("J2s", J2s)):
        assert f[key] == pytest.approx(want, rel=1e-12, abs=0.0), key
        assert all(type(x) is float for x in f[key]), key
    sched = feed_schedule(cfg)
    assert isinstance(sched, Table) and sched.times.tolist() == f["times"]
    # written back: the grain-unit lists, and in the comment the same rows in SI units
    line = next(x for x in to_toml(cfg).splitlines() if x.startswith("times = "))
    assert line.startswith(f"times = {f['times']!r}")
    assert line.endswith(f"(= [0, 0.25, 0.6, {90.0 / _GAMMA:.6g}] s)")


_LAB_FEED = {"units": {"grain_size": "0.8 mm"}, "silo": {"length": 10.0, "nx": 20},
             "run": {"rise": 2.0, "frames": 2, "vtk": False, "pictures": False}}


@pytest.mark.parametrize("feed, start", [
    ({"kind": "square", "period": "-2 s"}, "feed.period = -"),
    ({"kind": "square", "period": "0 s"}, "feed.period = 0.0 (given as '0 s'): must be > 0"),
    ({"kind": "sine", "period": "nan s", "amplitude": 0.5}, "feed.period = 'nan s': not a "
                                                            "quantity"),
    ({"kind": "square", "period": "3 mm"}, "feed.period = '3 mm': needs a time"),
    ({"kind": "square", "period": "1e999 s"}, "feed.period = '1e999 s': must be finite"),
    ({"kind": "square", "period": "2 s", "duty": "0.5 s"}, "feed.duty = '0.5 s': must be a "
                                                           "number"),
    ({"kind": "table", "times": ["0 s", "3 mm", "2 s"], "J1s": [1, 1, 1], "J2s": [1, 1, 1]},
     "feed.times[1] = '3 mm': needs a time"),
    ({"kind": "table", "times": ["0 s", "1 s", "nan s"], "J1s": [1, 1, 1], "J2s": [1, 1, 1]},
     "feed.times[2] = 'nan s': not a quantity"),
    ({"kind": "table", "times": ["0 s", "2 s", "1 s"], "J1s": [1, 1, 1], "J2s": [1, 1, 1]},
     "feed.times = "),
    ({"kind": "table", "times": ["-1 s", "2 s"], "J1s": [1, 1], "J2s": [1, 1]},
     "feed.times = "),
    ({"kind": "table", "times": [0, "1 s"], "J1s": ["1 cm^2/s", "2 s"], "J2s": [1, 1]},
     "feed.J1s[1] = '2 s': needs area per time"),
    ({"kind": "table", "times": [0, "1 s"], "J1s": [1, 1], "J2s": [1, "-1 cm^2/s"]},
     "feed.J2s[1] = -"),
    ({"kind": "table", "times": ["0 s", True], "J1s": [1, 1], "J2s": [1, 1]},
     "feed.times[1] = true: must be a number"),
    ({"kind": "table", "times": ["0 s"] * 10001, "J1s": [1, 1], "J2s": [1, 1]},
     "feed.times = ['0 s', "),   # too long to convert: refused by resolve, fast
])
def test_bad_feed_quantities_name_the_key(feed, start):
    import time

    from fipy_granular.config import resolve
    from fipy_granular.errors import ConfigError
    t0 = time.perf_counter()
    with pytest.raises((ConfigError, ParameterError)) as err:
        resolve({**_LAB_FEED, "feed": feed})
    msg = str(err.value)
    assert msg.startswith(start) and "\n" not in msg and len(msg) < 400, msg
    assert time.perf_counter() - t0 < 2.0
    key = start.split(" = ")[0]
    if "[" not in key and " = '" not in start and "'0 s', " not in start:
        # checked in grain units: the message shows the string given too
        assert "(given as " in msg, msg


@pytest.mark.parametrize("feed_toml, key", [
    ('kind = "square"\nperiod = "-2 s"', "feed.period"),
    ('kind = "square"\nperiod = "3 mm"', "feed.period = '3 mm'"),
    ('kind = "table"\ntimes = ["0 s", "1 s", "3 mm"]\nJ1s = [1, 1, 1]\nJ2s = [1, 1, 1]',
     "feed.times[2] = '3 mm'"),
])
def test_bad_feed_quantities_through_the_command_line(tmp_path, capsys, feed_toml, key):
    from fipy_granular.cli import main
    path = tmp_path / "bad.toml"
    path.write_text('[units]\ngrain_size = "0.8 mm"\n[silo]\nlength = 10.0\nnx = 20\n'
                    f'[feed]\n{feed_toml}\n[run]\nrise = 2.0\nframes = 2\n')
    out = tmp_path / "never"
    assert main(["run", str(path), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_bad_feed_element_in_a_subprocess_exits_2_without_traceback(tmp_path):
    from tests.conftest import cli
    path = tmp_path / "bad.toml"
    path.write_text('[units]\ngrain_size = "0.8 mm"\n[feed]\nkind = "table"\n'
                    'times = ["0 s", "2 cm^2/s"]\nJ1s = [1, 1]\nJ2s = [1, 1]\n')
    res = cli("run", str(path), "--output", str(tmp_path / "never"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "feed.times[1] = '2 cm^2/s': needs a time" in lines[0], res.stderr
