"""Hostile input: huge, tiny, non-finite, binary, nested, special files, radians, sweeps.

Each bad input raises a one-line :class:`ConfigError` (or :class:`ParameterError`
from the model) that names the key, fast and without allocating much.
"""

import math
import os
import re
import time
import tracemalloc
from pathlib import Path

import pytest

from fipy_granular import Mixture, ParameterError, presets
from fipy_granular import config as cfgmod
from fipy_granular.config import base as cfgbase
from fipy_granular.errors import ConfigError, SimulationError
from fipy_granular.run.sweep import MAX_CASES, expand_cases, load_sweep, run_case

TINY = {"silo": {"length": 10.0, "nx": 20}, "run": {"rise": 2.0, "frames": 2, "vtk": False,
                                                   "pictures": False}}


def refused(call, key, error=ConfigError, peak_mb=50.0, seconds=5.0):
    """``call()`` raises ``error`` naming ``key`` on one line, fast and small; the message."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(error, match=re.escape(key)) as info:
            call()
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(info.value)
    assert "\n" not in msg and "\r" not in msg, msg
    assert "Traceback" not in msg and 'File "' not in msg, msg
    assert elapsed < seconds, (elapsed, msg)
    assert peak < peak_mb * 1e6, (peak, msg)
    return msg


def merged(*parts):
    out = {}
    for part in parts:
        for section, keys in part.items():
            out.setdefault(section, {}).update(keys)
    return out


# ----------------------------------------------------------------- values
@pytest.mark.parametrize("raw,key", [
    ({"silo": {"nx": 10_000_000_000}}, "silo.nx = 10000000000"),
    ({"silo": {"nx": 2**63 - 1}}, f"silo.nx = {2**63 - 1}"),
    ({"silo": {"ny": 2**63 - 1}}, "silo.ny"),
    ({"silo": {"length": 1e300}}, "silo.length = 1e+300"),
    ({"silo": {"height": 1e300}}, "silo.height = 1e+300"),
    ({"silo": {"surface_layer": 1e300}}, "silo.surface_layer"),
    ({"feed": {"J1": 1e300}}, "feed.J1 = 1e+300"),
    ({"feed": {"J2": 1e300}}, "feed.J2 = 1e+300"),
    ({"feed": {"J1": 1e-300, "J2": 0.0}}, "feed.J1 = 1e-300"),
    ({"feed": {"J1": 0.0, "J2": 0.0}}, "feed.J2 = 0.0"),
    ({"mixture": {"gamma": 1e300}}, "mixture.gamma = 1e+300"),
    ({"mixture": {"gamma": 1e-300}}, "mixture.gamma = 1e-300"),
    ({"mixture": {"v": 1e9}}, "mixture.v = 1000000000.0"),
    ({"mixture": {"x0": 1e300}}, "mixture.x0 = 1e+300"),
    ({"mixture": {"x0": -1e300}}, "mixture.x0 = -1e+300"),
    ({"mixture": {"dx12": 1e3}}, "mixture.dx12 = 1000.0"),
    ({"mixture": {"lam": 1e4}}, "mixture.lam = 10000.0"),
    ({"mixture": {"x0": 0.0}}, "mixture.x0 = 0.0"),
    ({"mixture": {"x0": -0.4}}, "mixture.x0 = -0.4"),
    ({"mixture": {"dx12": 5.0}}, "mixture.dx12 = 5.0"),
    ({"mixture": {"x0": 10**400}}, "mixture.x0"),
    ({"run": {"frames": 1_000_000_000}}, "run.frames = 1000000000"),
    ({"run": {"rise": 1e300}}, "run.rise = 1e+300"),
    ({"run": {"duration": 1e300}}, "run.duration = 1e+300"),
    ({"run": {"checkpoint_seconds": 1e300}}, "run.checkpoint_seconds"),
])
def test_huge_tiny_and_vanishing_values_are_refused(raw, key):
    refused(lambda: cfgmod.resolve(raw), key)


def test_frames_cap_is_said():
    msg = refused(lambda: cfgmod.resolve({"run": {"frames": 10001}}), "run.frames = 10001")
    assert "10000" in msg
    assert cfgmod.resolve({"run": {"frames": 10000}})["run"]["frames"] == 10000


@pytest.mark.parametrize("raw,key", [
    ({"silo": {"nx": 10_000_000}}, "silo.nx = 10000000"),           # blamed ny before
    ({"silo": {"nx": 10_000_000, "ny": 1}}, "silo.nx = 10000000"),  # passed before
    ({"run": {"duration": 1e9}}, "run.duration = 1000000000.0"),
    ({"run": {"cfl": 1e-9}}, "run.cfl = 1e-09"),
    ({"run": {"gamma_dt": 1e-9}}, "run.gamma_dt = 1e-09"),
    ({"feed": {"J1": 1e-5, "J2": 0.0}}, "feed.J1 = 1e-05"),
])
def test_runs_of_too_many_steps_are_refused_naming_the_key(raw, key):
    """The explicit (reference) stepping, whose steps cfl and gamma_dt limit."""
    raw = {**raw, "run": {**raw.get("run", {}), "stepping": "reference"}}
    msg = refused(lambda: cfgmod.resolve(raw), key)
    assert "time steps" in msg and "2e+09" in msg


@pytest.mark.parametrize("raw,key", [
    ({"run": {"duration": 1e10}}, "run.duration = 10000000000.0"),
    ({"run": {"fast_cfl": 1e-9}}, "run.fast_cfl = 1e-09"),
    ({"feed": {"J1": 1e-5, "J2": 0.0}}, "feed.J1 = 1e-05"),
])
def test_fast_runs_of_too_many_steps_are_refused_too(raw, key):
    msg = refused(lambda: cfgmod.resolve(raw), key)
    assert "time steps" in msg and "2e+09" in msg


def test_the_step_estimate_is_close_to_a_real_run():
    cfg = cfgmod.resolve(TINY)
    est = cfgmod.estimate(cfg)
    silo, plan = cfgmod.build(cfg)
    silo.advance(plan["until"])
    assert 0.8 * silo.steps <= est["steps"] <= 1.25 * silo.steps


def test_estimate_of_a_resolved_config():
    cfg = cfgmod.resolve(merged(TINY, {"run": {"vtk": True, "frames": 4}}))
    est = cfgmod.estimate(cfg)
    nx, ny = cfg["silo"]["nx"], cfg["silo"]["ny"]
    assert (est["nx"], est["ny"], est["cells"]) == (nx, ny, nx * ny)
    assert est["frames"] == 4
    assert est["frame_bytes"] >= 7 * 8 * nx * ny
    assert est["memory_bytes"] >= 10 * 8 * nx * ny
    assert est["checkpoint_bytes"] >= 3 * 8 * nx * ny
    assert est["disk_bytes"] >= 4 * est["frame_bytes"] + est["checkpoint_bytes"]
    assert est["steps"] > 0
    quiet = cfgmod.estimate(cfgmod.resolve(TINY))  # vtk = false: no frames on disk
    assert quiet["disk_bytes"] < quiet["frame_bytes"]


@pytest.fixture
def two_gb(monkeypatch):
    # where every geometry's schema looks it up (config.base.check_memory, their one check)
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 2e9)


@pytest.mark.parametrize("raw,key", [
    ({"silo": {"nx": 1_000_000}}, "silo.nx = 1000000: 1000000 x "),
    ({"silo": {"nx": 200, "ny": 200_000}}, "silo.ny = 200000: 200 x 200000 deposit cells"),
    # past the cell budget the default rows are up to 2 d (numerics.state.default_rows)
    ({"silo": {"height": 4e5}}, "silo.height = 400000.0: 200 x 200000 deposit cells"),
    ({"run": {"rise": 2e5}}, "run.rise = 200000.0: 200 x "),
])
def test_a_deposit_larger_than_the_memory_is_refused(two_gb, raw, key):
    msg = refused(lambda: cfgmod.resolve(raw), key)
    assert re.search(r"need (about|at least) [\d.]+ GB of memory, this machine has 2 GB "
                     "available(; or coarser cells .*)?$", msg), msg
    # a size set by the default grid (2 cells per grain size) says how to coarsen it; one
    # the config gave (nx, ny) does not
    named = key.split(" = ")[0] in ("silo.nx", "silo.ny")
    assert ("set silo.nx and silo.ny" in msg) is not named, msg


def _free_memory_now():
    """Bytes available, read here independently: /proc/meminfo's MemAvailable (else the
    free physical pages), lowered to what a cgroup v2 limit leaves."""
    found = []
    meminfo = Path("/proc/meminfo")
    if meminfo.exists():
        found += [int(line.split()[1]) * 1024 for line in meminfo.read_text().splitlines()
                  if line.startswith("MemAvailable:")]
    if not found:
        found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    cgroup = Path("/sys/fs/cgroup")
    if (cgroup / "memory.max").exists():
        limit = (cgroup / "memory.max").read_text().strip()
        if limit.isdigit():
            used = int((cgroup / "memory.current").read_text().strip())
            found.append(max(int(limit) - used, 0))
    return min(found)


def test_available_memory_is_read():
    """The memory the checks compare with is this machine's, in bytes: between two
    independent readings taken just before and after (memory in use moves meanwhile, hence
    10 % either side)."""
    before = _free_memory_now()
    avail = cfgbase.available_memory()
    after = _free_memory_now()
    assert isinstance(avail, int) and avail > 0
    assert 0.9 * min(before, after) <= avail <= 1.1 * max(before, after)


def test_height_and_ny_still_default_from_the_plan():
    cfg = cfgmod.resolve({})
    s = cfg["silo"]
    assert s["ny"] == math.ceil(2 * s["height"]) and s["height"] > 50
    assert cfgmod.resolve(cfg) == cfg  # resolving a resolved config changes nothing


# ----------------------------------------------------------------- config files
def _write(path, data):
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


@pytest.mark.parametrize("name,data,why", [
    ("binary", bytes(range(256)) * 8, "not UTF-8"),
    ("latin1", "[silo]\ngeometry = \"h\xf6pper\"\n".encode("latin-1"), "not UTF-8"),
    ("utf16", "[silo]\nnx = 30\n".encode("utf-16"), "not UTF-8"),
    ("nul", b"[silo]\nnx = 30\x00\n", "not valid TOML"),
    ("tables", "x = " + "{a = " * 100_000 + "1" + "}" * 100_000, "nested too deeply"),
    ("arrays", "x = " + "[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ("big", "# " + "x" * (1 << 20) + "\n", "larger than the limit of 1 MiB"),
])
def test_hostile_config_files(tmp_path, name, data, why):
    path = _write(tmp_path / f"{name}.toml", data)
    msg = refused(lambda: cfgmod.load(path), "config = ")
    assert why in msg


def test_config_special_files_are_not_read(tmp_path):
    assert "is a directory" in refused(lambda: cfgmod.load(tmp_path), "config = ")
    link = tmp_path / "zero.toml"
    link.symlink_to("/dev/zero")
    assert "not a regular file" in refused(lambda: cfgmod.load(link), "config = ")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    assert "not a regular file" in refused(lambda: cfgmod.load(fifo), "config = ")


def test_a_toml_error_does_not_quote_the_file(tmp_path):
    path = _write(tmp_path / "c.toml", "[silo]\nnx = SECRET-PASSWORD-123\n")
    msg = refused(lambda: cfgmod.load(path), "not valid TOML (at line 2")
    assert "SECRET" not in msg


def test_long_and_multiline_keys_and_values_are_quoted_short():
    msg = refused(lambda: cfgmod.resolve({"silo": {"geometry": "a\n" * 10_000}}),
                  "silo.geometry")
    assert len(msg) < 400
    msg = refused(lambda: cfgmod.resolve({"silo": {"x\ny" * 1000: 1}}), "silo.")
    assert len(msg) < 400
    msg = refused(lambda: cfgmod.resolve({"silo": {"nx": list(range(100_000))}}), "silo.nx")
    assert len(msg) < 400


# ----------------------------------------------------------------- geometry
FLOOR = 'floor = [[0.0, 0.0], [0.5, 0.1], [1.0, 0.0]]\n'


@pytest.mark.parametrize("text,why", [
    ("floor = [[0.0, nan], [1.0, 0.0]]\n", "finite"),
    ("floor = [[0.0, 0.0], [1.0, inf]]\n", "finite"),
    ("floor = [[0.0, 0.0], [-inf, 0.0]]\n", "finite"),
    ("floor = [[0.0, 0.0], [1.0, 1e300]]\n", "y/L <= 10"),
    ("floor = [[0.0, 0.0], [1.0]]\n", "pairs"),
    ("floor = [[0.0, \"a\"], [1.0, 0.0]]\n", "pairs"),
    ("floor = [[0.0, true], [1.0, 0.0]]\n", "pairs"),
    ("floor = 3\n", "list"),
    ("description = 'no floor'\n", "no floor"),
    ("floor = [[0.0, 0.0], [1.0, 0.0]] SECRET\n", "not valid TOML"),
    ("x = " + "[" * 20_000 + "]" * 20_000 + "\n", "nested too deeply"),
    ("# " + "x" * (70 << 10) + "\n" + FLOOR, "larger than the limit of 64 KiB"),
])
def test_bad_geometry_files(tmp_path, text, why):
    path = _write(tmp_path / "floor.toml", text)
    msg = refused(lambda: cfgmod.resolve({"silo": {"geometry": str(path)}}), "silo.geometry = ")
    assert why in msg and "SECRET" not in msg


def test_geometry_special_files_are_refused(tmp_path):
    assert "is a directory" in refused(
        lambda: cfgmod.resolve({"silo": {"geometry": str(tmp_path)}}), "silo.geometry")
    link = tmp_path / "zero.toml"
    link.symlink_to("/dev/zero")
    assert "not a regular file" in refused(
        lambda: cfgmod.resolve({"silo": {"geometry": str(link)}}), "silo.geometry")
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    assert "not a regular file" in refused(
        lambda: cfgmod.resolve({"silo": {"geometry": str(fifo)}}), "silo.geometry")
    assert "no such file" in refused(
        lambda: cfgmod.resolve({"silo": {"geometry": str(tmp_path / "missing.toml")}}),
        "silo.geometry")
    # a directory named like a mesh: a bare name is a file of meshes/ only
    assert "no such geometry" in refused(
        lambda: cfgmod.resolve({"silo": {"geometry": "meshes"}}), "silo.geometry = 'meshes'")


def test_geometry_path_is_relative_to_the_config_file(tmp_path, monkeypatch):
    conf = tmp_path / "conf"
    conf.mkdir()
    _write(conf / "floor.toml", FLOOR)
    _write(conf / "run.toml", '[silo]\ngeometry = "floor.toml"\nnx = 20\nlength = 10.0\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    cfg = cfgmod.load(conf / "run.toml")
    assert cfg["silo"]["geometry"] == str((conf / "floor.toml").resolve())
    # a dict config without base_dir: relative to the current directory
    with pytest.raises(ConfigError, match="silo.geometry = 'floor.toml': no such file"):
        cfgmod.resolve({"silo": {"geometry": "floor.toml"}})
    monkeypatch.chdir(conf)
    assert cfgmod.resolve({"silo": {"geometry": "floor.toml", "nx": 20, "length": 10.0}}) == cfg
    assert cfgmod.resolve({"silo": {"geometry": "./floor.toml", "nx": 20, "length": 10.0}},
                          base_dir=conf) == cfg
    # the resolved config.toml of an output directory finds it again, from anywhere
    out = tmp_path / "out"
    out.mkdir()
    (out / "config.toml").write_text(cfgmod.to_toml(cfg))
    monkeypatch.chdir(elsewhere)
    again = cfgmod.load(out / "config.toml")
    assert again == cfg and cfgmod.config_hash(again) == cfgmod.config_hash(cfg)
    silo, _ = cfgmod.build(again)
    assert silo.deposit.floor.max() > 0.5  # the peaked floor was read


def test_bare_geometry_names_stay_names():
    for name in ("rectangle", "inclined", "hopper"):
        assert cfgmod.resolve({"silo": {"geometry": name}})["silo"]["geometry"] == name


# ----------------------------------------------------------------- angles in radians
@pytest.mark.parametrize("build", [
    lambda: Mixture.canonical(0.6, 40, 43, 37, x0=0.4),
    lambda: Mixture.minimal(0.6, 41.0, 46.0, 39.0, m=0.4),
])
def test_radians_are_refused_by_the_model(build):
    msg = refused(build, "theta11 = 0.6: angles are in degrees; 0.6 looks like radians "
                         "(34.4 degrees)", error=ParameterError)
    assert "2 degrees" in msg


def test_radians_in_a_config():
    refused(lambda: cfgmod.resolve({"mixture": {"theta12": 0.7}}),
            "mixture.theta12 = 0.7: angles are in degrees; 0.7 looks like radians (40.1 degrees)")
    # 2 degrees and above are degrees
    Mixture.canonical(40, 40, 43, 37, x0=0.4).with_params(theta21=2.0)


def test_no_preset_uses_angles_that_look_like_radians():
    for name in presets.PRESETS:
        mix = presets.get(name)
        assert min(mix.theta11_deg, mix.theta22_deg, mix.theta12_deg, mix.theta21_deg) >= 2.0


# ----------------------------------------------------------------- preset inequalities
@pytest.mark.parametrize("preset,over,case,text", [
    ("case-a", {"theta12": 38.0}, "A", "theta22 < theta12"),
    ("case-a", {"theta12": 37.0, "theta21": 43.0}, "A", "theta21 < theta11"),
    ("case-b", {"theta21": 45.0}, "B", "theta12 = theta21"),
    ("case-c", {"theta21": 40.0}, "C", "theta21 < theta22"),
    ("case-d", {"theta12": 47.0}, "D", "theta12 < theta22"),
    ("complete-segregation", {"theta21": 40.0}, "C", "theta21 < theta22"),
])
def test_overrides_of_a_preset_keep_its_case(preset, over, case, text):
    msg = refused(lambda: cfgmod.resolve({"mixture": {"preset": preset, **over}}),
                  f"mixture.preset = {preset!r}: case {case}: {text}")
    with pytest.raises(ParameterError) as api:  # the Python API says the same
        presets.get(preset, **over)
    assert str(api.value) in msg
    assert presets.case_of(preset) == case


def test_stratification_has_no_case_and_takes_any_override():
    assert presets.case_of("stratification") is None
    cfgmod.resolve({"mixture": {"preset": "stratification", "theta12": 30.0}})
    # without a preset, no case is checked
    cfgmod.resolve({"mixture": {"preset": "", "theta11": 40.0, "theta22": 40.0,
                                "theta12": 38.0, "theta21": 37.0, "x0": 0.4}})


# ----------------------------------------------------------------- vanishing rates
def test_vanishing_collision_rates_are_refused_by_the_model():
    refused(lambda: Mixture.canonical(40, 40, 43, 37, x0=0.0), "x0 = 0.0: x_1(theta11)",
            error=ParameterError)
    refused(lambda: Mixture.canonical(40, 40, 43, 37, x0=-0.4), "x0 = -0.4", error=ParameterError)
    refused(lambda: Mixture.canonical(40, 40, 43, 37, x0=0.4, dx12=0.4),
            "dx12 = 0.4: x_2(theta22)", error=ParameterError)
    # x_2(theta22) = gamma/2 (theta22 - theta11) + x0 - dx12 < 0 through the angles
    refused(lambda: Mixture.canonical(80, 10, 85, 5, x0=0.3), "x0 = 0.3: x_2(theta22)",
            error=ParameterError)
    refused(lambda: presets.case_b(x0=0.0), "x0 = 0.0", error=ParameterError)


def test_every_preset_builds_swaps_and_has_a_steady_exponent():
    from fipy_granular.physics import steady
    for name in presets.PRESETS:
        mix = presets.get(name)
        t11, t22, _, _ = mix.angles
        assert mix.x1(t11) > 0 and mix.x2(t22) > 0
        if mix.lam == 0:
            mix.swapped()
    for name in ("case-a", "case-b", "case-c", "case-d"):
        assert math.isfinite(steady.power_law_exponent(presets.get(name)))


def test_config_shows_the_rate_as_given_in_units_of_gamma():
    msg = refused(lambda: cfgmod.resolve({"mixture": {"gamma": 2.0, "x0": 300.0}}),
                  "mixture.x0 = 300.0: ")
    assert "100 gamma" in msg
    refused(lambda: cfgmod.resolve({"mixture": {"gamma": 4.0, "x0": -0.25}}),
            "mixture.x0 = -0.25: ")


# ----------------------------------------------------------------- sweeps
def sweep_spec(axes, **base):
    return {"mode": "product", "base": merged(TINY, base), "axes": axes}


@pytest.mark.parametrize("axes,key", [
    ({"feed.J1": [0.5, -1.0]}, "sweep.axes.feed.J1 = -1.0: feed.J1 = -1.0"),
    ({"mixture.theta11": [32.0, 95.0]}, "sweep.axes.mixture.theta11 = 95.0"),
    ({"silo.nx": [20, 10**10]}, "sweep.axes.silo.nx = 10000000000"),
    ({"run.frames": [2, 10**9]}, "sweep.axes.run.frames"),
    ({"mixture.lam": [4.0, "x"]}, "sweep.axes.mixture.lam = [4.0, 'x']: mixed types"),
    ({"mixture.lam": [1, True]}, "sweep.axes.mixture.lam = [1, true]: mixed types"),
    ({"mixture.lam": [[1.0], [2.0]]}, "sweep.axes.mixture.lam"),
    ({"mixture.lam": [1.0] * 101, "feed.J1": [0.5] * 101}, "sweep.axes: 10201 cases"),
])
def test_bad_sweep_axes_fail_at_load(axes, key):
    refused(lambda: load_sweep(sweep_spec(axes)), key)


def test_a_case_combination_that_breaks_the_preset_case_fails_at_load():
    spec = sweep_spec({"mixture.theta12": [43.0, 38.0]}, mixture={"preset": "case-a"})
    refused(lambda: load_sweep(spec), "mixture.theta12 = 38.0")
    spec = sweep_spec({"mixture.theta12": [38.0], "mixture.theta21": [37.0, 36.0]},
                      mixture={"preset": "case-a"})
    msg = refused(lambda: load_sweep(spec), "sweep case (")
    assert "case A" in msg


def test_many_cases_are_counted_before_they_are_listed():
    axes = {f"mixture.{k}": [1.0] * 1000 for k in ("lam", "x0", "dx12")}
    refused(lambda: load_sweep(sweep_spec(axes)), f"more than the limit of {MAX_CASES}",
            seconds=2.0)


@pytest.mark.parametrize("data,why", [
    (bytes(range(256)), "not UTF-8"),
    ("x = " + "{a = " * 100_000 + "1" + "}" * 100_000, "nested too deeply"),
    ("# " + "x" * (1 << 20), "larger than the limit of 1 MiB"),
])
def test_hostile_sweep_files(tmp_path, data, why):
    path = _write(tmp_path / "s.toml", data)
    assert why in refused(lambda: load_sweep(path), "sweep = ")


def test_sweep_geometry_path_is_relative_to_the_sweep_file(tmp_path, monkeypatch):
    _write(tmp_path / "floor.toml", FLOOR)
    path = _write(tmp_path / "s.toml", '[base]\nsilo = { geometry = "floor.toml", nx = 20, '
                                       'length = 10.0 }\nrun = { rise = 2.0 }\n'
                                       '[axes]\n"feed.J1" = [0.3, 0.5]\n')
    monkeypatch.chdir(tmp_path.parent)
    spec = load_sweep(path)
    assert spec["base"]["silo"]["geometry"] == str((tmp_path / "floor.toml").resolve())
    assert load_sweep(spec) == spec  # a reloaded spec means the same from anywhere
    for _, raw in expand_cases(spec):
        cfgmod.resolve(raw)


@pytest.mark.parametrize("exc", [
    ZeroDivisionError("float division by zero"),
    OSError(28, "No space left on device"),
    SimulationError("the state turned non-finite\n  at cell 3\n  at t = 2.5"),
    KeyError("layers"),
    RuntimeError(""),
])
def test_run_case_records_any_failure_on_one_line(tmp_path, monkeypatch, exc):
    import fipy_granular.run.job as job

    def boom(cfg, output, **kwargs):
        raise exc
    monkeypatch.setattr(job, "run_resolved", boom)  # what run_case calls
    res = run_case(merged(TINY), tmp_path / "case")
    assert res["status"] == "failed" and res["metrics"] is None
    assert res["error"].startswith(type(exc).__name__)
    assert "\n" not in res["error"]
    assert (tmp_path / "case" / "error.txt").read_text() == res["error"] + "\n"


def test_a_failing_case_does_not_stop_the_others(tmp_path, monkeypatch):
    """Run time failures of any kind are recorded; the other cases finish."""
    from dask.distributed import Client, LocalCluster

    import fipy_granular.run.job as job
    from fipy_granular.run.sweep import sweep
    real = job.run_resolved

    def flaky(cfg, output, **kwargs):
        j1 = cfg["feed"]["J1"]
        if j1 == 0.3:
            raise SimulationError("the state turned non-finite\nat cell 3")
        if j1 == 0.4:
            raise ZeroDivisionError("division by zero")
        return real(cfg, output=output, **kwargs)
    monkeypatch.setattr(job, "run_resolved", flaky)  # what run_case calls
    spec = sweep_spec({"feed.J1": [0.3, 0.4, 0.5]})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        ds = sweep(spec, output=tmp_path / "sw", client=client, progress=False)
    status = [str(s) for s in ds["status"].values]
    errors = [str(e) for e in ds["error"].values]
    assert status == ["failed", "failed", "done"], (status, errors)
    assert errors[0] == "SimulationError: the state turned non-finite"
    assert errors[1] == "ZeroDivisionError: division by zero"
    table = (tmp_path / "sw" / "summary.csv").read_text().splitlines()
    assert len(table) == 4  # a header and one line per case: no message broke a line
