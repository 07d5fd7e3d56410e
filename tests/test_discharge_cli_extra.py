"""``fipy-granular discharge`` (docs/model.md, section 5.4): its dry run, its series in
physical coordinates, and its refusals around a fill that changed or moved (issues 17, 18).

The dry run's step count is held against the docs' rule for a whole discharge,
``fraction V / (cfl D dy)`` steps (V read from the fill's own metrics.json), and against
the dry run of a fill's config with a ``[discharge]`` section (the same estimate: one
definition).  The physical series are read back with pyvista and their points
compared with the grain-unit series' times the grain size of the config (0.8 mm, read off
the config's own string); the arrays and times bit for bit.
"""

import json
import math
import re
import shutil

import numpy as np
import pytest

from fipy_granular.cli import main
from fipy_granular.config.api import resolve
from fipy_granular.geometries import geometry_of
from fipy_granular.io import load_checkpoint
from fipy_granular.run.job import run_job

#: the fill of tests/test_discharge.py: a silo 40 d wide, 20 d of rise
FILL = {"silo": {"length": 40.0, "nx": 80},
        "run": {"rise": 20.0, "frames": 4, "vtk": False, "pictures": False}}
FILL_TOML = ('[silo]\nlength = 40.0\nnx = 80\n[run]\nrise = 20.0\nframes = 4\nvtk = false\n'
             'pictures = false\n')
#: a fill in laboratory units whose own series are in metres; its grain size, in metres
D = 0.8e-3
UNITS_FILL = {"units": {"grain_size": "0.8 mm"}, "silo": {"length": 30.0, "nx": 60},
              "run": {"rise": 5.0, "frames": 1, "pictures": False,
                      "coordinates": "physical"}}


@pytest.fixture(scope="module")
def fill(tmp_path_factory):
    out = tmp_path_factory.mktemp("fill") / "run"
    run_job(FILL, output=out, quiet=True)
    return out


@pytest.fixture(scope="module")
def units_fill(tmp_path_factory):
    out = tmp_path_factory.mktemp("ufill") / "run"
    run_job(UNITS_FILL, output=out, quiet=True)
    return out


def listing(path):
    return sorted((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in path.iterdir())


def run_cli(capsys, *argv):
    capsys.readouterr()
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def number(pattern, text):
    m = re.search(pattern, text)
    assert m, (pattern, text)
    return float(m.group(1).replace(",", ""))


def test_the_dry_run_writes_nothing_and_counts_the_models_steps(fill, tmp_path, capsys):
    """Steps: the docs' rule fraction V / (cfl D dy) for the advection (0.99, cfl 0.4, D = 6,
    dy = 0.5 d), V the fill's poured volume; nothing written, not even OUT."""
    before = listing(fill)
    out = tmp_path / "out"
    status, text, err = run_cli(capsys, "discharge", fill, "-o", out, "--dry-run",
                                "--outlet-width", "6")
    assert status == 0 and err == "", err
    assert not out.exists() and listing(fill) == before
    assert list(tmp_path.iterdir()) == []
    balance = json.loads((fill / "metrics.json").read_text())["mass_balance"]
    volume = sum(sp["poured"] for sp in balance.values())  # d^2 (grain units)
    steps = number(r"steps: about ([\d,]+)", text)
    assert steps == math.ceil(0.99 * volume / (0.4 * 6.0 * 0.5)), (steps, volume)
    assert number(r"cells: deposit 80 x (\d+)", text) == 172  # the fill's grid (its height)
    assert "memory: about" in text and "disk: at most" in text
    assert "ns per cell and step, measured now" in text
    print(text)


@pytest.mark.parametrize("rate", [None, 0.5])
def test_a_fill_with_discharge_and_the_discharge_of_its_fill_estimate_alike(
        fill, tmp_path, capsys, rate):
    """`run CONFIG --dry-run` of the fill with a [discharge] section and `discharge RUN
    --dry-run` of that fill: the same discharge steps, cells, duration and memory.  At a
    low rate (0.5 v d) the surface flow's steps outnumber the advection's (which do not
    depend on the rate): both count them."""
    opts = ["--outlet-width", "6"] + ([] if rate is None else ["--rate", str(rate)])
    cfg_file = tmp_path / "both.toml"
    cfg_file.write_text(FILL_TOML + "[discharge]\noutlet_width = 6.0\n"
                        + ("" if rate is None else f"rate = {rate}\n"))
    (tmp_path / "fill.toml").write_text(FILL_TOML)
    _, alone, _ = run_cli(capsys, "discharge", fill, "-o", tmp_path / "out", "--dry-run", *opts)
    _, both, _ = run_cli(capsys, "run", cfg_file, "--dry-run")
    s1, only_fill, _ = run_cli(capsys, "run", tmp_path / "fill.toml", "--dry-run")
    steps = number(r"steps: about ([\d,]+)", alone)
    m = re.search(r"the discharge: \d+ ns per cell and step x ([\d,]+) cells x ([\d,]+) "
                  r"steps", both)
    assert m, both
    assert float(m.group(1).replace(",", "")) == 80 * 172
    assert float(m.group(2).replace(",", "")) == steps
    assert number(r"steps: about ([\d,]+)", both) == \
        number(r"steps: about ([\d,]+)", only_fill) + steps
    duration = number(r"duration ([\d.e+]+) / gamma", alone)
    assert number(r"duration ([\d.e+]+) / gamma", both) == pytest.approx(
        number(r"duration ([\d.e+]+) / gamma", only_fill) + duration, rel=1e-5)  # 6 digits
    advection = math.ceil(0.99 * 1447.83 / (0.4 * 6.0 * 0.5))
    if rate is None:
        assert steps <= advection + 1
    else:
        # the surface flow's steps grow as the duration, 1/Q (20 times Beverloo's 10.16 v d)
        assert steps > 4 * advection
    # memory: the combined run holds the fill's and the discharge's (the estimates, in bytes)
    raw = {"discharge": {"fill": str(fill), "outlet_width": 6.0}}
    if rate is not None:
        raw["discharge"]["rate"] = rate
    combined = {**FILL, "discharge": dict(raw["discharge"])}
    del combined["discharge"]["fill"]
    est = {name: geometry_of(c).estimate(c) for name, c in
           (("alone", resolve(raw)), ("both", resolve(combined)), ("fill", resolve(FILL)))}
    assert est["both"]["memory_bytes"] == est["fill"]["memory_bytes"] + \
        est["alone"]["memory_bytes"]
    assert est["alone"]["steps"] == steps


@pytest.mark.parametrize("case", ["foreign", "unfinished", "discharge", "wide", "b", "rate",
                                  "inside", "coordinates"])
def test_the_dry_run_refuses_what_the_discharge_refuses(fill, tmp_path, capsys, case):
    """The same one line and exit status 2 with and without --dry-run; nothing written."""
    run = fill
    opts = []
    out = tmp_path / "out"
    if case == "foreign":
        run = tmp_path / "foreign"
        run.mkdir()
        (run / "notes.txt").write_text("not a run\n")
    elif case == "unfinished":  # a fill killed before its first checkpoint
        run = tmp_path / "unfinished"
        run.mkdir()
        shutil.copy(fill / "config.toml", run / "config.toml")
    elif case == "discharge":
        run = tmp_path / "dis"
        run.mkdir()
        (run / "config.toml").write_text(f'[discharge]\nfill = "{fill}"\n')
    elif case == "inside":
        out = fill / "sub"
    else:
        opts = {"wide": ["--outlet-width", "100"], "b": ["--kinematic-b", "-1"],
                "rate": ["--rate", "0"], "coordinates": ["--coordinates", "physical"]}[case]
    before = sorted(p.name for p in tmp_path.iterdir())
    fill_before = listing(fill)
    errs = []
    for dry in (["--dry-run"], []):
        status, text, err = run_cli(capsys, "discharge", run, "-o", out, *opts, *dry, "-q")
        assert status == 2 and err.count("\n") == 1 and "Traceback" not in err, (dry, err)
        assert err.startswith("error: ") and text == ""
        errs.append(err)
    assert errs[0] == errs[1]
    assert sorted(p.name for p in tmp_path.iterdir()) == before and listing(fill) == fill_before
    print(errs[0])


def test_dry_run_and_resume_are_one_line(fill, tmp_path, capsys):
    status, _, err = run_cli(capsys, "discharge", fill, "-o", tmp_path / "o", "--dry-run",
                             "--resume")
    assert status == 2 and err.count("\n") == 1
    assert "--dry-run and --resume" in err


def _series(out, name):
    import pyvista as pv
    return pv.read(out / name)


def test_a_standalone_discharge_writes_its_series_in_metres(units_fill, tmp_path, capsys):
    """The fill's own run.coordinates (physical) is the default; --coordinates grains gives
    the series in d.  Points: grains x 0.8 mm (read back by pyvista); the arrays, the times,
    outlet.csv and the checkpoint bit for bit."""
    metres, grains = tmp_path / "metres", tmp_path / "grains"
    for out, opts in ((metres, []), (grains, ["--coordinates", "grains"])):
        status, _, err = run_cli(capsys, "discharge", units_fill, "-o", out,
                                 "--outlet-width", "6", "-q", *opts)
        assert status == 0, err
    assert resolve_run(metres).get("coordinates") == "physical"
    assert "coordinates" not in resolve_run(grains)  # the default stays out of the config
    frames = sorted(p.name for p in grains.glob("deposit_*.vti"))
    assert len(frames) == 41 and sorted(p.name for p in metres.glob("deposit_*.vti")) == frames
    for name in (frames[0], frames[-1], "surface_00000.vtp", "surface_00040.vtp"):
        a, b = _series(grains, name), _series(metres, name)
        assert np.allclose(b.points, a.points * D, rtol=1e-14, atol=0.0), name
        assert np.abs(a.points).max() > 10.0  # in d: the cell is 30 d wide
        for data in ("point_data", "cell_data"):
            want, got = getattr(a, data), getattr(b, data)
            assert sorted(got.keys()) == sorted(want.keys())
            for key in want.keys():
                assert np.array_equal(np.asarray(got[key]), np.asarray(want[key]),
                                      equal_nan=True), (name, key)
        assert np.array_equal(b.field_data["time"], a.field_data["time"])
    dep = _series(metres, frames[-1])
    assert dep.bounds[1] == pytest.approx(30 * D, rel=1e-14)  # x = L = 24 mm
    for name in ("deposit.pvd", "surface.pvd", "outlet.csv"):
        assert (metres / name).read_bytes() == (grains / name).read_bytes(), name
    a, b = load_checkpoint(grains / "checkpoint.npz")[0], load_checkpoint(metres / "checkpoint.npz")[0]
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def resolve_run(out):
    from fipy_granular.config.api import load
    return load(out / "config.toml")["run"]


def test_physical_coordinates_need_the_fills_units(fill, tmp_path, capsys):
    status, _, err = run_cli(capsys, "discharge", fill, "-o", tmp_path / "o",
                             "--coordinates", "physical")
    assert status == 2 and err.count("\n") == 1 and not (tmp_path / "o").exists()
    assert "--coordinates = 'physical': the fill" in err and "no [units] grain size" in err
    status, _, err = run_cli(capsys, "discharge", fill, "-o", tmp_path / "o",
                             "--coordinates", "metres")
    assert status == 2 and "--coordinates = 'metres': must be 'grains' or 'physical'" in err


@pytest.fixture()
def finished(fill, tmp_path, capsys):
    """A copy of the fill and its finished discharge (D = 6 d, 2 frames of a short run)."""
    run, out = tmp_path / "fill", tmp_path / "out"
    shutil.copytree(fill, run)
    status, _, err = run_cli(capsys, "discharge", run, "-o", out, "--outlet-width", "6", "-q")
    assert status == 0, err
    return run, out


def test_a_resume_after_the_fill_changed_names_the_fill(finished, tmp_path, capsys):
    """The fill re-run (another rise) under the discharge: a --resume with options used to
    say 'different config'; now it names the fill and the way out (a --resume without
    options goes on from OUT's copy; a new discharge with --overwrite)."""
    run, out = finished
    changed = {k: dict(v) for k, v in FILL.items()}
    changed["run"]["rise"] = 22.0
    run_job(changed, output=run, overwrite=True, quiet=True)
    status, _, err = run_cli(capsys, "discharge", run, "-o", out, "--resume",
                             "--outlet-width", "6")
    assert status == 2 and err.count("\n") == 1 and "different config" not in err, err
    assert f"discharge.fill = '{run}': that fill has changed since this discharge began" in err
    assert "--resume without options" in err and "--overwrite" in err


def test_a_resume_naming_a_moved_fill_or_another_option_says_so(finished, tmp_path, capsys):
    run, out = finished
    moved = tmp_path / "moved"
    shutil.move(run, moved)
    status, _, err = run_cli(capsys, "discharge", moved, "-o", out, "--resume")
    assert status == 2 and err.count("\n") == 1 and "different config" not in err, err
    assert f"discharge.fill = '{moved}': not the fill OUT discharges" in err
    assert f"`fipy-granular run --resume {out}`" in err
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "-q"]) == 2  # the way out it names: it runs,
    assert "that run is complete" in capsys.readouterr().err  # up to this one being complete
    status, _, err = run_cli(capsys, "discharge", run, "-o", out, "--resume",
                             "--outlet-width", "6")
    assert status == 2 and err.count("\n") == 1, err
    assert err.startswith(f"error: discharge.fill = '{run}': no such directory; a --resume with "
                          "options reads the fill again; without them (--resume alone) it goes "
                          "on from OUT's own copy"), err
    shutil.move(moved, run)
    status, _, err = run_cli(capsys, "discharge", run, "-o", out, "--resume",
                             "--outlet-width", "8")
    assert status == 2 and err.count("\n") == 1 and "different config" not in err, err
    assert ("--outlet-width = 8.0 (it began with discharge.outlet_width = 6.0): the discharge "
            "in") in err
    # two options changed: both named in the one line (only the first was)
    status, _, err = run_cli(capsys, "discharge", run, "-o", out, "--resume",
                             "--outlet-width", "8", "--kinematic-b", "7")
    assert status == 2 and err.count("\n") == 1, err
    assert ("--outlet-width = 8.0 (it began with discharge.outlet_width = 6.0); "
            "--kinematic-b = 7.0 (it began with discharge.kinematic_b = ") in err, err


def test_a_discharge_config_naming_a_fill_takes_the_key_too(units_fill, tmp_path):
    """``[discharge] fill = ...`` with ``[units]`` and ``[run] coordinates = "physical"``:
    the series in metres (the cell's width 30 d = 24 mm); the key's default stays out of the
    resolved config (its hash as before)."""
    import pyvista as pv
    base = {"units": {"grain_size": "0.8 mm"},
            "discharge": {"fill": str(units_fill), "outlet_width": 6.0},
            "run": {"fraction": 0.2, "frames": 1, "pictures": False}}
    plain = resolve(base)
    assert "coordinates" not in plain["run"]
    grains = {**base, "run": {**base["run"], "coordinates": "grains"}}
    assert resolve(grains) == plain
    physical = {**base, "run": {**base["run"], "coordinates": "physical"}}
    run_job(physical, output=tmp_path / "out", quiet=True)
    dep = pv.read(tmp_path / "out" / "deposit_00001.vti")
    assert dep.bounds[1] == pytest.approx(30 * D, rel=1e-14)
