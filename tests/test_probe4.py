"""What a stranger's probe and a review found on 2026-12-17 (issue 18), each reproduced.

Small sizes only: constructors, resolvers and one-line command-line refusals.
"""

import pytest

import fipy_granular as fg
import fipy_granular.config.base as cfgbase
from fipy_granular.cli import main
from fipy_granular.config.api import resolve
from fipy_granular.errors import ConfigError, ParameterError


def _in_units(gamma):
    """The stratification preset with the grain size d = v / gamma changed."""
    base = fg.presets.stratification()
    return base.with_params(gamma=gamma * base.gamma)


@pytest.mark.parametrize("gamma", [2.0, 10.0, 1250.0])
def test_api_defaults_equal_the_configs_in_any_units(gamma):
    """fg.Silo and fg.CylindricalSilo without height / ny / nz in units where d != 1 get the
    rows their config gets (the height / d, 111.00000000000001, gave one row more)."""
    mix = _in_units(gamma)
    d = mix.grain_size
    for length in (10.0, 37.0, 55.5):
        cfg = resolve({"silo": {"length": length}})["silo"]
        silo = fg.Silo(mix, length * d, feed=(0.5 * mix.v * d, 0.5 * mix.v * d))
        assert (silo.nx, silo.ny) == (cfg["nx"], cfg["ny"]), (gamma, length)
        assert silo.height == pytest.approx(cfg["height"] * d, rel=1e-12)
    c = resolve({"cylinder": {"radius": 23.0}})["cylinder"]
    cyl = fg.CylindricalSilo(mix, 23.0 * d, spout_radius=2.0 * d)
    assert (cyl.nr, cyl.nz) == (c["nr"], c["nz"])


@pytest.mark.parametrize("gamma", [2.0, 10.0])
def test_the_drums_default_cells_are_two_per_grain_of_its_radius_in_any_units(gamma):
    """fg.Drum without n: 2 ceil(R / d), as its config's estimate assumes (it took the
    radius in the mixture's units: 6 cells, refused, for a 30 d drum of d = 0.1)."""
    mix = _in_units(gamma)
    d = mix.grain_size
    drum = fg.Drum(mix, 30.0 * d, fill=0.5, omega=0.002 * mix.gamma)
    assert drum.n == 60


def test_a_drum_config_in_other_units_runs_its_default_grid(tmp_path):
    cfg = tmp_path / "drum.toml"
    cfg.write_text("[mixture]\npreset = \"stratification\"\ngamma = 10.0\n[drum]\n"
                   "radius = 15.0\n[run]\nrotations = 0.01\nframes = 1\nvtk = false\n"
                   "pictures = false\n")
    assert main(["run", str(cfg), "-o", str(tmp_path / "out"), "--quiet"]) == 0


@pytest.mark.parametrize("kwargs, text", [
    (dict(length="100"), "length = '100': must be a number"),
    (dict(length=100.0, height="50"), "height = '50': must be a number"),
    (dict(length=100.0, feed=("0.5", 0.5)), "feed J1 = '0.5': must be a number"),
    (dict(length=100.0, feed=(True, 0.5)), "feed J1 = True: must be a number"),
    (dict(length=100.0, heap_angle=0.5), "heap_angle = 0.5: angles are in degrees"),
    (dict(length=100.0, heap_angle=95.0), "heap_angle = 95.0: angles are in degrees"),
])
def test_the_api_refuses_what_a_config_refuses(kwargs, text):
    """Numbers as strings, booleans as feeds and a radian-looking heap angle with the
    default empty start: a config refuses each; the API accepted them."""
    with pytest.raises(ParameterError) as exc:
        fg.Silo(fg.presets.stratification(), **kwargs)
    assert str(exc.value).startswith(text)
    with pytest.raises(ConfigError):
        resolve({"silo": {"heap_angle": kwargs["heap_angle"]}} if "heap_angle" in kwargs
                else {"silo": {"length": "100"}})


def test_a_memory_refusal_at_the_default_grid_names_the_width(monkeypatch):
    """A width whose default nx (2 per grain) is the finer direction: the refusal names
    silo.length, which the config gave, and says how to coarsen (it named silo.nx)."""
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 2e8)
    with pytest.raises(ConfigError) as exc:
        resolve({"silo": {"length": 3000.5}})
    text = str(exc.value)
    assert text.startswith("silo.length = 3000.5: 6001 x ") and "set silo.nx and silo.ny" in text
    with pytest.raises(ParameterError, match=r"^length = 1000000\.0: 2000000 x 120 deposit"):
        fg.Silo(fg.presets.stratification(), 1e6, height=60.0, ny=120)


@pytest.mark.parametrize("argv", [
    ["run", "--output", "b" * 300],
    ["info", "b" * 300],
    ["discharge", "a" * 300, "-o", "x", "--dry-run"],
])
def test_a_path_too_long_is_bad_input_in_one_cut_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "file name too long" in err
    assert len(err) < 200 and "\n" not in err


@pytest.mark.parametrize("length", ["1e-6", "1e300"])
def test_steady_has_the_configs_length_range(length, capsys):
    assert main(["steady", "--preset", "case-b", "--length", length]) == 2
    assert "must lie in [1, 1e+06] grain sizes" in capsys.readouterr().err


def test_a_discharge_dry_run_refuses_other_units_as_the_discharge_does(tmp_path, capsys):
    """A discharge config whose [units] grain size is not its fill's: the dry run refused
    nothing (exit 0, an estimate) where the run refuses it (exit 2); both refuse it now."""
    fill = tmp_path / "fill"
    (tmp_path / "fill.toml").write_text(
        '[units]\ngrain_size = "0.8 mm"\n[silo]\nlength = 20.0\n[run]\nrise = 2.0\n'
        "frames = 1\npictures = false\nvtk = false\n")
    assert main(["run", str(tmp_path / "fill.toml"), "-o", str(fill), "--quiet"]) == 0
    cfg = tmp_path / "dis.toml"
    cfg.write_text(f'[units]\ngrain_size = "1 mm"\n[discharge]\nfill = "{fill}"\n')
    capsys.readouterr()
    for argv in (["run", str(cfg), "--dry-run"], ["run", str(cfg), "-o", str(tmp_path / "o")]):
        assert main(argv) == 2
        assert "the fill's grain size is 0.8 mm" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("raw, start", [
    ({"cylinder": {"radius": 1e4}}, "cylinder.radius = 10000.0: 20000 x "),
    ({"cylinder": {"radius": 20.0, "height": 1e7}}, "cylinder.height = 10000000.0: 40 x "),
    ({"cylinder": {"radius": 20.0, "height": 90.0, "nz": 10**7}}, "cylinder.nz = 10000000: "),
    ({"cylinder": {"radius": 20.0}, "run": {"duration": 1e9}}, "run.duration = 1000000000.0: "),
])
def test_a_cylinder_too_large_for_the_memory_names_a_key_the_config_gave(raw, start,
                                                                       monkeypatch):
    """The rows were blamed as cylinder.nz = 27716 for a config that set only the radius.
    (A machine of 2 GB: the rows past the cell budget are 2 d, and a 1e4 d cylinder would
    fit a large machine and be refused for its steps instead.)"""
    import fipy_granular.config.base as cfgbase
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 2e9)
    with pytest.raises(ConfigError) as exc:
        resolve(raw)
    assert str(exc.value).startswith(start) and "of memory" in str(exc.value)


@pytest.mark.parametrize("raw, start", [
    ({"silo": {"length": 30.0, "height": 5.0}, "run": {"duration": 100.0}}, "silo.height"),
    ({"cylinder": {"radius": 50.0, "height": 5.0}, "run": {"duration": 1000.0}},
     "cylinder.height"),
])
def test_a_height_too_low_for_a_duration_names_the_duration(raw, start):
    """A config that gave run.duration was told to 'lower run.rise'."""
    with pytest.raises(ConfigError) as exc:
        resolve(raw)
    assert str(exc.value).startswith(start) and str(exc.value).endswith("lower run.duration")
    raw["run"] = {}
    with pytest.raises(ConfigError, match="lower run.rise$"):
        resolve(raw)


def test_a_cylinder_with_a_large_feed_has_room_for_its_rolling_layer(tmp_path, capsys):
    """Q1 = Q2 = 3000 v d^2 in a 20 d silo: the default height keeps room for the rolling
    layer at the spout, (Q1 + Q2) / (2 pi r_s v) = 477 d (the run stopped on 'the deposit
    reached the top of the silo (height = 36)', a height the user never gave); the API's
    default is the config's; the run ends with a note that the grains still roll."""
    import math
    raw = {"cylinder": {"radius": 20.0}, "feed": {"Q1": 3e3, "Q2": 3e3},
           "run": {"rise": 5.0, "frames": 2, "pictures": False, "vtk": False}}
    from fipy_granular.geometries.cylinder.sizes import margin
    c = resolve(raw)["cylinder"]
    assert c["height"] >= 6e3 / (2 * math.pi * 2.0)
    cyl = fg.CylindricalSilo(fg.presets.stratification(), 20.0, feed=(3e3, 3e3))
    at_default_rise = resolve({**raw, "run": {}})["cylinder"]  # the API's: run.rise = 50 d
    assert (cyl.height, cyl.nz) == (at_default_rise["height"], at_default_rise["nz"])
    # the default feed, pi r_s v d each, makes a layer of 1 d: the margin stays 5 d
    assert margin(2 * math.pi * 2.0, 2.0) == 5.0
    from fipy_granular.run.job import run_job
    result = run_job(resolve(raw), output=tmp_path / "out", quiet=True)
    assert any("still roll at the end" in n for n in result["notes"])


@pytest.mark.parametrize("written, text", [
    ("config", "holds its config.toml only; `fipy-granular discharge"),
    ("empty", "is left empty"),
    ("nothing", "nothing was written"),
])
def test_a_discharge_stopped_before_its_checkpoint_says_what_it_left(
        tmp_path, monkeypatch, capsys, written, text):
    """A Ctrl-C or SIGTERM in a discharge's first second said 'nothing was written' when it
    had written its config.toml, or left an empty directory (a stranger's probe)."""
    import fipy_granular.run.job as job
    fill = tmp_path / "fill"
    (tmp_path / "fill.toml").write_text("[silo]\nlength = 20.0\n[run]\nrise = 2.0\n"
                                        "frames = 1\npictures = false\nvtk = false\n")
    assert main(["run", str(tmp_path / "fill.toml"), "-o", str(fill), "--quiet"]) == 0
    out = tmp_path / "dis"

    def stopped(cfg, output, **kw):
        if written != "nothing":
            out.mkdir()
        if written == "config":
            (out / "config.toml").write_text("")
        raise KeyboardInterrupt
    monkeypatch.setattr(job, "run_job", stopped)
    capsys.readouterr()
    assert main(["discharge", str(fill), "-o", str(out), "--quiet"]) == 130
    assert text in capsys.readouterr().err


def test_a_run_stopped_before_its_first_checkpoint_resumes_from_its_config_toml(tmp_path):
    """What a stop in a run's first second leaves (its config.toml, no checkpoint) resumes
    from that config: the advice was '--overwrite', which without the config ran the
    built-in default over it."""
    from fipy_granular.config.api import to_toml
    from fipy_granular.io.atomic import atomic_write_text
    from fipy_granular.io.outdir import OutputDirectory
    from fipy_granular.run.job import run_job
    cfg = resolve({"silo": {"length": 24.0},
                   "run": {"rise": 2.0, "frames": 2, "pictures": False, "vtk": False}})
    out = tmp_path / "out"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", to_toml(cfg))
    a = run_job(None, output=out, resume=True, quiet=True)
    b = run_job(cfg, output=tmp_path / "fresh", quiet=True)
    assert a["steps"] == b["steps"] and a["mass_balance"] == b["mass_balance"]
    from fipy_granular.config.api import load
    assert load(out / "config.toml")["silo"]["length"] == 24.0  # its own config, kept


@pytest.mark.parametrize("raw, text", [
    ({"drum": {"radius": 15.0, "omega": 1e-12}},
     r"^run\.rotations = 5\.0: about [\d.e+]+ time steps, more than 2e\+09; fewer rotations "
     r"or a coarser drum\.n$"),
    ({"drum": {"radius": 15.0, "omega": 1e-12}, "run": {"duration": 1e10}},
     r"^run\.duration = 10000000000\.0: about [\d.e+]+ time steps, more than 2e\+09; fewer"),
])
def test_the_step_limit_names_the_key_to_change(raw, text):
    """config.flow.check_step_limit, the one refusal of both (a cylinder that long is
    refused for its memory first): run.rotations, or run.duration when the config gives
    it (the probe's drum of omega = 1e-12: 4.19e+14 steps)."""
    with pytest.raises(ConfigError, match=text):
        resolve(raw)
