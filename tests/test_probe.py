"""What the last fault probe found (issue 19), each reproduced on the code it was found in.

Legal configs that could never finish, checks that trusted too much, files and
directories a refused command touched, messages that named no key.  Each test
reproduces what the probe reported of the code before this change.
"""

import json
import os
import stat

import numpy as np
import pytest

from fipy_granular import cli
from fipy_granular.config.api import estimate, resolve
from fipy_granular.errors import CheckpointError, ConfigError, OutputError
from fipy_granular.io.checkpoint import load_checkpoint, save_checkpoint
from fipy_granular.io.outdir import OutputDirectory
from fipy_granular.run.job import run_job
from fipy_granular.run.report import summarise

SMALL = {"silo": {"length": 20.0, "nx": 20}, "run": {"rise": 4.0, "frames": 4, "vtk": False,
                                                       "pictures": False}}


def _refused(raw):
    with pytest.raises(ConfigError) as exc:
        resolve(raw)
    return str(exc.value)


# ------------------------------------------------------------------ runs that cannot finish
def test_a_feed_of_a_tiny_period_is_refused_naming_its_period():
    """A step lands on every edge of a square feed: a period of 1e-9 is 2e13 steps."""
    for period in (1e-9, 1e-300):
        text = _refused({"feed": {"kind": "square", "period": period}})
        assert text.startswith(f"feed.period = {period!r}:") and "edge" in text, text


def test_the_estimate_counts_a_step_per_feed_edge():
    """The dry run counts what the run does: at least a step per piece of the feed."""
    cfg = resolve({**SMALL, "feed": {"kind": "square", "period": 0.01}})
    duration = cfg["run"]["rise"]  # a lower bound of the fill's duration at J = 1
    est = estimate(cfg)["steps"]
    assert est >= 2 * duration / 0.01, est  # two edges a period


def test_a_table_ending_low_is_timed_exactly_and_refused():
    """The table pours most of the fill at its last, tiny rate: 1e12 / gamma, not 1e4."""
    text = _refused({"feed": {"kind": "table", "times": [0.0, 10.0, 20.0],
                              "J1s": [0.5, 0.5, 1e-9], "J2s": [0.5, 0.5, 1e-9]}})
    assert text.startswith("feed.J1s = [0.5, 0.5, 1e-09]:") and "low" in text, text


def test_a_cylinder_spout_wider_than_its_layer_lines_finishes(tmp_path):
    """Radius 20, spout 15: the line r = 0.7 r_w = 14 lies in the spout; its layers are null,
    and the run completes (it failed at its end, and so did every --resume)."""
    cfg = {"cylinder": {"radius": 20.0, "spout_radius": 15.0, "nr": 20},
           "run": {"rise": 4.0, "frames": 2, "vtk": False, "pictures": False}}
    m = run_job(cfg, output=tmp_path / "out", quiet=True)
    assert m["layers_70"]["count"] is None and m["layers_70"]["r"] == pytest.approx(14.0)
    assert isinstance(m["layers_85"]["count"], int)


# ------------------------------------------------------------------ checkpoints
def _finished_run(tmp_path):
    out = tmp_path / "run"
    run_job(SMALL, output=out, quiet=True)
    return out


def _rewrite(path, state=None, meta=None):
    s, m = load_checkpoint(path)
    s.update(state or {})
    m.update(meta or {})
    m["complete"] = False
    save_checkpoint(path, s, m)


def test_a_checkpoint_listing_no_frames_at_its_end_is_refused(tmp_path):
    out = _finished_run(tmp_path)
    _rewrite(out / "checkpoint.npz", meta={"frames": [], "frame_means": []})
    with pytest.raises(CheckpointError, match="lists 0 frames written by t ="):
        run_job(None, output=out, resume=True, quiet=True)


def test_a_step_count_beyond_an_int64_s_room_is_refused(tmp_path):
    out = _finished_run(tmp_path)
    _rewrite(out / "checkpoint.npz", state={"steps": np.int64(2**63 - 10)})
    with pytest.raises(CheckpointError, match="'steps' holds 9223372036854775798, above"):
        run_job(None, output=out, resume=True, quiet=True)


# ------------------------------------------------------------------ files read back
def test_info_reads_a_hostile_metrics_json_in_one_line(tmp_path):
    out = _finished_run(tmp_path)
    (out / "metrics.json").write_text("[" * 100000 + "]" * 100000)
    assert any("nested too deeply" in line for line in summarise(out))
    (out / "metrics.json").unlink()
    with open(out / "metrics.json", "wb") as fh:  # 20 MB (sparse): not read whole
        fh.truncate(20 * 2**20)
    assert any("more than the limit" in line for line in summarise(out))
    (out / "metrics.json").unlink()
    os.mkfifo(out / "metrics.json")  # reading it would hang
    assert any("not a regular file" in line for line in summarise(out))


# ------------------------------------------------------------------ units and sizes
@pytest.mark.parametrize("raw, key", [
    ({"silo": {"length": 1e-300}}, "silo.length"),
    ({"silo": {"length": 5e-324}}, "silo.length"),
    ({"cylinder": {"radius": 1e-300}}, "cylinder.radius"),
    ({"silo": {"length": "3 planck_length"}, "units": {"grain_size": "1 mm"}}, "silo.length"),
    ({"units": {"grain_size": "1e300 m"}}, "units.grain_size"),
    ({"units": {"grain_size": "1e-300 mm"}}, "units.grain_size"),
    ({"feed": {"kind": "table", "times": [0.0, 1.0], "J1s": [1e4, 1.0], "J2s": [1.0, 1.0]}},
     "feed.J1s[0]"),
    ({"feed": {"kind": "table", "times": [0.0, 1.0], "J1s": [1.0, 1.0], "J2s": [1e300, 1.0]}},
     "feed.J2s[0]"),
])
def test_absurd_sizes_are_one_line_naming_the_key(raw, key):
    text = _refused(raw)
    assert text.startswith(f"{key} = ") and "\n" not in text, text


def test_a_drum_with_steep_angles_names_the_mixture_key():
    """The drum's slides start 10 degrees above its largest repose angle: the message named
    ``slide_angle = None``, no key of the config."""
    text = _refused({"drum": {}, "mixture": {"preset": "", "theta11": 80.0, "theta22": 82.0,
                                             "theta12": 81.0, "theta21": 81.0, "x0": 0.1}})
    assert text.startswith("mixture.theta22 = 82.0:"), text


# ------------------------------------------------------------------ files and directories
def test_a_refused_overwrite_creates_nothing(tmp_path, monkeypatch):
    """``-o nonexistent/../foreign --overwrite``: the foreign folder gets no lock file and
    ``nonexistent/`` is not made."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "thesis.txt").write_text("years of work")
    assert cli.main(["run", "-o", "nonexistent/../foreign", "--overwrite", "--quiet"]) == 2
    assert sorted(os.listdir(tmp_path)) == ["foreign"]
    assert os.listdir(tmp_path / "foreign") == ["thesis.txt"]


def test_resume_removes_what_a_kill_left_half_written(tmp_path):
    out = _finished_run(tmp_path)
    leftovers = [".profiles.png.a1b2c3d4.tmp.png", ".metrics.json.zz99yy88.tmp"]
    for name in leftovers:
        (out / name).write_bytes(b"half")
    (out / ".notes.tmp").write_text("the user's")  # not the package's form: kept
    with OutputDirectory(out, "resume"):
        pass
    left = set(os.listdir(out))
    assert not left & set(leftovers) and ".notes.tmp" in left


def test_a_marker_without_a_ledger_adopts_nothing(tmp_path):
    """A folder of a version before the ledger: a user's ``*.png`` there is not adopted, so
    ``--overwrite`` is refused and the picture stays."""
    out = tmp_path / "old"
    out.mkdir()
    (out / ".fipy-granular").write_text(json.dumps({"written_by": "fipy_granular",
                                                     "version": "0.1.0", "kind": "run"}))
    (out / "holiday.png").write_bytes(b"\x89PNG the user's")
    with pytest.raises(OutputError, match="holiday.png"):
        with OutputDirectory(out, "overwrite"):
            pass
    assert (out / "holiday.png").read_bytes() == b"\x89PNG the user's"


def test_a_cache_parent_planted_by_another_user_is_refused(tmp_path):
    """The numba cache holds pickles: every directory from the leaf up to the package's own
    must be this user's and writable by no one else (only the leaf was checked)."""
    from fipy_granular import _jit
    planted = tmp_path / "fipy_granular-0"
    planted.mkdir()
    leaf = planted / "numba-x"
    assert _jit._usable(str(leaf)) and _jit._private_chain(str(leaf), str(planted))
    os.chmod(planted, 0o1777)
    assert not _jit._private_chain(str(leaf), str(planted))
    if os.getuid() == 0:  # root can plant it as another user
        os.chmod(planted, 0o755)
        os.chown(planted, 65534, 65534)
        assert not _jit._private_chain(str(leaf), str(planted))


def test_no_temporary_directory_at_all_compiles_in_process(monkeypatch):
    """With no writable place, the cache is None (compile in each process); it raised
    'No usable temporary directory found'."""
    import tempfile
    from fipy_granular import _jit

    def none():
        raise FileNotFoundError("No usable temporary directory found")
    monkeypatch.setattr(tempfile, "gettempdir", none)
    monkeypatch.setattr(_jit, "_usable", lambda path: False)
    assert list(_jit._candidates())[-1][0].endswith(f"fipy_granular/numba-{_jit._HASH}")
    monkeypatch.setattr(_jit, "_CHOSEN", [])
    assert _jit.cache_dir() is None


# ------------------------------------------------------------------ signals
def test_ctrl_c_after_the_config_is_written_says_so(tmp_path, monkeypatch, capsys):
    """A Ctrl-C between config.toml and the first checkpoint said "nothing was written"."""
    import fipy_granular.run.job as job

    def interrupted(cfg, output, **kw):
        os.makedirs(output)
        open(os.path.join(output, "config.toml"), "w").close()
        raise KeyboardInterrupt
    monkeypatch.setattr(job, "run_job", interrupted)
    assert cli.main(["run", "-o", str(tmp_path / "out"), "--quiet"]) == 130
    err = capsys.readouterr().err
    assert "config.toml only" in err and "nothing was written" not in err


# ------------------------------------------------------------------ the step rules
def test_the_same_physics_in_other_time_units_runs(tmp_path):
    """gamma = 1000 is gamma = 1 in other units: it broke at step 212 (a drained cell's
    round-off below zero made the screening exp(+960)); now it fills, conserving mass, at
    the same rise rate."""
    runs = {}
    for g in (1.0, 1000.0):
        runs[g] = run_job({**SMALL, "mixture": {"gamma": g}}, output=tmp_path / f"g{g:g}",
                          quiet=True)
    for m in runs.values():
        for sp in ("species1", "species2"):
            assert abs(m["mass_balance"][sp]["relative_residual"]) < 1e-10
    # grain units: the same fill to the round-off the two step sequences part by
    assert runs[1000.0]["rise_rate"]["measured"] == pytest.approx(
        runs[1.0]["rise_rate"]["measured"], rel=1e-3)


@pytest.mark.parametrize("raw, key", [
    ({"drum": {}, "run": {"cfl": 0.5, "gamma_dt": 0.5}}, "run.cfl"),
    ({"drum": {}, "run": {"cfl": 0.4, "gamma_dt": 0.4}}, "run.cfl"),
    ({"run": {"stepping": "reference", "cfl": 0.5, "gamma_dt": 0.25}}, "run.cfl"),
    ({"run": {"stepping": "reference", "cfl": 0.2, "gamma_dt": 0.7}}, "run.gamma_dt"),
])
def test_step_parameters_that_break_runs_are_refused(raw, key):
    """The pairs that broke a run (the drum at cfl = gamma_dt = 0.5 in 12 steps) are outside
    2 cfl + gamma_dt <= 1, where a cell feeding both faces while capturing keeps R >= 0."""
    assert _refused(raw).startswith(f"{key} = ")


# ------------------------------------------------------------------ XDMF series on resume
@pytest.mark.parametrize("harm", ["corrupt", "delete", "swap"])
def test_resume_verifies_the_xdmf_frames_it_keeps(tmp_path, harm):
    """An earlier frame corrupted, deleted or swapped was kept silently by --resume, and then
    meshio could not read the series."""
    out = tmp_path / "run"
    run_job({**SMALL, "run": {**SMALL["run"], "vtk": True, "output": "xdmf"}}, output=out,
            quiet=True)
    (out / "metrics.json").unlink()
    _rewrite(out / "checkpoint.npz")
    one, two = out / "deposit_00001.h5", out / "deposit_00002.h5"
    if harm == "corrupt":
        one.write_bytes(b"\x89HDF\r\n garbage")
    elif harm == "delete":
        one.unlink()
    else:
        tmp = out / "x.h5"
        one.rename(tmp), two.rename(one), tmp.rename(two)
    with pytest.raises(CheckpointError, match="deposit_00001.h5: .*changed since it was"):
        run_job(None, output=out, resume=True, quiet=True)


def test_the_default_height_holds_a_feed_far_past_the_thin_flow():
    """J1 = J2 = 700: the first step (nothing rolls yet) lays the feed's layer in the pour
    column at once; the default height now leaves room for it (it overflowed at t = 0)."""
    from fipy_granular.config.api import build
    cfg = resolve({"silo": {"length": 40.0, "nx": 80}, "feed": {"J1": 700.0, "J2": 700.0},
                   "run": {"rise": 10.0}})
    model, plan = build(cfg)
    model.advance(plan["until"])
    balance = model.mass_balance()
    assert model.t == plan["until"]
    assert abs(balance["species1"]["relative_residual"]) < 1e-10


def test_a_signal_while_the_results_are_written_stops_there(tmp_path, monkeypatch):
    """SIGTERM while the pictures were drawn killed the process (exit -15, a temporary left,
    the checkpoint not complete); now the run stops at the next file, with its checkpoint,
    and --resume finishes the results."""
    import signal
    from fipy_granular.geometries.silo.geometry import SiloGeometry
    from fipy_granular.run.job import Interrupted
    drawn = []

    def pictures(self, model, frame_values=(), cfg=None):
        def first(m, path):
            drawn.append("first")
            if drawn.count("first") == 1:  # arrives while this picture is drawn, once
                os.kill(os.getpid(), signal.SIGTERM)
            open(path, "wb").write(b"first")

        def second(m, path):
            drawn.append("second")
            open(path, "wb").write(b"second")
        return [("deposit.png", first), ("profiles.png", second)]
    monkeypatch.setattr(SiloGeometry, "pictures", pictures)
    out = tmp_path / "run"
    with pytest.raises(Interrupted):
        run_job({**SMALL, "run": {**SMALL["run"], "pictures": True}}, output=out, quiet=True)
    assert drawn == ["first"] and (out / "metrics.json").is_file()
    assert not load_checkpoint(out / "checkpoint.npz")[1]["complete"]
    assert not [n for n in os.listdir(out) if ".tmp" in n]
    run_job(None, output=out, resume=True, quiet=True)
    assert drawn == ["first", "first", "second"]
    assert load_checkpoint(out / "checkpoint.npz")[1]["complete"]


def test_a_drum_past_the_thin_flow_is_refused_by_the_config_and_the_api():
    """omega = 1 gamma at R = 20 d: a flowing layer of 200 d held the whole bed (numpy warnings,
    a null segregation index); the Python API ran omega = 2 (the CLI refused omega > 1)."""
    import fipy_granular as fg
    from fipy_granular.errors import ParameterError
    assert _refused({"drum": {"radius": 20.0, "omega": 1.0}}).startswith("drum.omega = 1.0:")
    with pytest.raises(ParameterError, match=r"^omega = 2.0: the steady flowing layer"):
        fg.Drum(fg.presets.stratification(), 50.0, omega=2.0)
    resolve({"drum": {"radius": 20.0, "omega": 0.02}})  # within: accepted


def test_a_sweep_stopped_by_sigterm_keeps_its_summary(tmp_path, monkeypatch, capsys):
    """SIGTERM killed a sweep with the default action: no summary of its finished cases.  The
    command turns it into the Ctrl-C path, whose summary is written by the sweep's finally."""
    import signal
    import fipy_granular.run.sweep as sweep_module
    spec = tmp_path / "s.toml"
    spec.write_text('[base]\nrun = { rise = 4.0, frames = 2 }\nsilo = { length = 20.0, '
                    'nx = 20 }\n[axes]\n"mixture.lam" = [4.0, 12.0]\n')
    seen = []
    before = signal.getsignal(signal.SIGTERM)

    def sweep(spec, output, **kw):
        os.kill(os.getpid(), signal.SIGTERM)  # the handler raises KeyboardInterrupt here
        seen.append("not reached")
    monkeypatch.setattr(sweep_module, "sweep", sweep)
    assert cli.main(["sweep", str(spec), "-o", str(tmp_path / "sw"), "--quiet"]) == 130
    # the stand-in wrote nothing: the line says so (a real sweep's: 'finished cases are kept')
    assert not seen and capsys.readouterr().err == ("interrupted before the sweep started; "
                                                    "nothing was written\n")
    assert signal.getsignal(signal.SIGTERM) == before  # put back


def test_the_constructor_checks_what_the_builders_check():
    """``Mixture(kind="canonical", ...)`` with radian angles and no x0 died in steady_fill with
    numba's TypingError; it is refused at once, as Mixture.canonical refuses it."""
    import fipy_granular as fg
    from fipy_granular.errors import ParameterError
    with pytest.raises(ParameterError, match=r"^theta11 = 0.7: angles are in degrees"):
        fg.Mixture(kind="canonical", gamma=1.0, v=1.0, lam=0.0, theta11_deg=0.7,
                   theta22_deg=0.8, theta12_deg=0.75, theta21_deg=0.75)
    with pytest.raises(ParameterError, match=r"^x0 = None: must be a number"):
        fg.Mixture(kind="canonical", gamma=1.0, v=1.0, lam=0.0, theta11_deg=40.0,
                   theta22_deg=45.0, theta12_deg=42.0, theta21_deg=42.0)
    with pytest.raises(ParameterError, match=r"^kind = 'linear'"):
        fg.Mixture(kind="linear", gamma=1.0, v=1.0, lam=0.0)


@pytest.mark.parametrize("craft, why", [("deposit raised", "layers thicker|do not balance"),
                                        ("rolling raised", "do not balance"),
                                        ("R of 1e300", "do not balance"),
                                        ("time-weights late", "laying times later")])
def test_a_crafted_checkpoint_that_breaks_conservation_is_refused(tmp_path, craft, why):
    """Books consistent cell by cell but not with what was poured (extra rows laid, R1 of
    1e300 that then hung the step, tsum of 1e300 that corrupted t_laid) resumed."""
    out = _finished_run(tmp_path)
    state, _ = load_checkpoint(out / "checkpoint.npz")
    if craft == "deposit raised":  # the top layer of every column counted twice
        change = {"layer1": 2 * state["layer1"]}
        change["h"] = state["h"] + state["layer1"] / (20.0 / 20)
    elif craft == "rolling raised":
        change = {"R1": state["R1"] + 1.0}
    elif craft == "R of 1e300":
        change = {"R1": np.full_like(state["R1"], 1e300)}
    else:
        change = {"tsum": np.where(state["tsum"] > 0, 1e300, 0.0)}
    _rewrite(out / "checkpoint.npz", state=change)
    (out / "metrics.json").unlink()
    with pytest.raises(CheckpointError, match=why):
        run_job(None, output=out, resume=True, quiet=True)


def test_a_drum_checkpoint_holding_other_volumes_is_refused(tmp_path):
    """The drum's books were not checked: an emptied bed, a store raised by 1e6 resumed."""
    from fipy_granular.geometries.drum.schema import build
    model, _ = build(resolve({"drum": {"radius": 10.0, "omega": 0.01}}))
    good = model.state()
    model.restore(good)  # its own state: accepted
    for change in ({"vol1": 0 * good["vol1"]}, {"sub1": good["sub1"] + 1e6}):
        with pytest.raises(CheckpointError, match="do not balance"):
            model.restore({**good, **change})
    assert model.totals() == pytest.approx(model._initial_totals, rel=1e-12)


@pytest.mark.parametrize("raw, key", [
    ({"silo": {"initial": "heap", "heap_angle": 0.6}}, "silo.heap_angle"),
    ({"cylinder": {"initial": "heap", "heap_angle": 0.6}}, "cylinder.heap_angle"),
])
def test_every_angle_key_gets_the_radians_check(raw, key):
    """heap_angle = 0.6 (radians) built a heap a grain high (issue 18)."""
    assert _refused(raw).startswith(f"{key} = 0.6: angles are in degrees")


def test_a_sweep_case_whose_metrics_json_is_a_fifo_is_run_not_read(tmp_path):
    """A FIFO named metrics.json in a case hung the sweep (it was read to see whether the case
    had finished); now it is not a finished case: the case is finished again and its
    metrics.json written over the FIFO."""
    from fipy_granular.run.sweep import run_case
    case = tmp_path / "case"
    assert run_case(SMALL, str(case))["status"] == "done"
    (case / "metrics.json").unlink()
    os.mkfifo(case / "metrics.json")
    got = run_case(SMALL, str(case))
    assert got["status"] == "done", got
    assert stat.S_ISREG(os.lstat(case / "metrics.json").st_mode)


def test_out_of_memory_names_no_geometry_s_keys(monkeypatch, capsys):
    """A cylinder's out-of-memory said 'lower silo.nx or silo.ny'."""
    import fipy_granular.run.job as job

    def oom(*args, **kwargs):
        raise MemoryError
    monkeypatch.setattr(job, "run_job", oom)
    assert cli.main(["run", "--quiet", "-o", "nowhere"]) == 1
    err = capsys.readouterr().err
    assert "out of memory" in err and "silo." not in err


def test_the_dry_run_of_a_very_fine_silo_answers(tmp_path):
    """The cost is measured on a piece at most 2000 cells wide; for 1e6 cells of 0.1 grain
    that piece was 0.2 d wide, and the lower bound of silo.length refused it."""
    from fipy_granular.run.report import dry_run
    lines = dry_run({"silo": {"nx": 1000000, "ny": 1, "height": 1000.0},
                     "run": {"rise": 1.0}})
    assert lines[0].startswith("cells: 1000000 along the slope")
    assert any(line.startswith("expected time: about") for line in lines)


def test_a_run_of_years_is_refused_before_anything_is_built(tmp_path):
    """nx = 1e7: 1.2e9 steps of 1e7 cells were accepted (and ignored SIGTERM while the deposit
    was set up); it is refused in seconds with one line naming the key and --force."""
    import time
    path = tmp_path / "huge.toml"
    path.write_text("[silo]\nnx = 10000000\nny = 1\nheight = 1000.0\n")
    start = time.monotonic()
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert time.monotonic() - start < 20  # about 3 s here: the plan's arrays of nx only
    assert not (tmp_path / "out").exists()


def test_keys_that_no_schema_has_are_no_unit_keys():
    """drum.angle and drum.slide_angle were listed as unit keys (a quantity was converted) but
    refused as unknown: the unit kinds are now read off the schemas themselves."""
    from fipy_granular.config.units import dimensional_keys
    from fipy_granular.geometries import all_geometries
    known = {f"{s}.{k}" for g in all_geometries() for s, keys in g.schema.items() for k in keys}
    assert set(dimensional_keys()) <= known
    assert "drum.angle" not in dimensional_keys() and "drum.slide_angle" not in known
    text = _refused({"drum": {"angle": "30 deg"}, "units": {"grain_size": "1 mm"}})
    assert text.startswith("drum.angle: unknown key"), text


def test_info_tells_a_running_run_and_reads_a_sweep(tmp_path):
    """`info` called a running run "interrupted" (with advice to resume it) and refused a sweep
    folder (issue 18)."""
    import subprocess
    import sys
    out = _finished_run(tmp_path)
    _rewrite(out / "checkpoint.npz")  # as a run in progress leaves it
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time\nfrom filelock import FileLock\n"
        f"lock = FileLock({str(out / '.fipy-granular.lock')!r})\nlock.acquire()\n"
        "print('held', flush=True)\ntime.sleep(30)\n")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        text = "\n".join(summarise(out))
        assert "running (another process holds its lock)" in text and "resume with" not in text
    finally:
        holder.kill()
        holder.wait()
    assert "interrupted" in "\n".join(summarise(out))
    sweep = tmp_path / "sweep"
    with OutputDirectory(sweep, "new", kind="sweep"):
        (sweep / "summary.csv").write_text("case,status,regime\na,done,stratification\n"
                                           "b,failed,failed\n")
    lines = summarise(sweep)
    assert lines[0].startswith("sweep in") and "1 done, 1 failed of 2 cases" in lines[-1]


def test_the_steady_command_and_small_messages_of_the_trial(tmp_path, capsys):
    """Issue 18's new user: `steady --config` ignored the config's length and feed; its angle
    of -95.76 deg at the wall went unflagged; '1 cm2/s' said nothing of powers; a drum's
    omega = 2 did not suggest a rotation rate; a cylinder's units.gap was ignored silently."""
    cfg = tmp_path / "s.toml"
    cfg.write_text("[silo]\nlength = 40.0\n[feed]\nJ1 = 0.3\nJ2 = 0.9\n")
    assert cli.main(["steady", "--config", str(cfg)]) == 0
    out = capsys.readouterr().out
    assert "L = 40 d, feed fraction J1/(J1+J2) = 0.25" in out
    assert cli.main(["steady", "--preset", "stratification"]) == 0
    wall = [line for line in capsys.readouterr().out.splitlines() if "(wall)" in line][0]
    assert "theta = -95.76 deg (below zero" in wall
    assert "cm^2, not cm2" in _refused({"feed": {"J1": "1 cm2/s"},
                                        "units": {"grain_size": "1 mm"}})
    assert '"2 rpm"' in _refused({"drum": {"omega": 2.0}})
    assert _refused({"cylinder": {}, "units": {"grain_size": "1 mm", "gap": "5 mm"}}
                    ).startswith("units.gap = '5 mm':")


def test_redraw_draws_a_finished_run_s_pictures_again(tmp_path, capsys):
    """`fipy-granular redraw RUN` (issue 18: users expected it), and progress through the final
    files (silence after 100% before)."""
    out = tmp_path / "run"
    run_job({**SMALL, "run": {**SMALL["run"], "pictures": True}}, output=out, quiet=False)
    err = capsys.readouterr().err
    assert "writing deposit.png (1/2)" in err and "writing profiles.png (2/2)" in err
    (out / "deposit.png").unlink()
    assert cli.main(["redraw", str(out), "--quiet"]) == 0
    assert (out / "deposit.png").read_bytes()[:4] == b"\x89PNG"
    _rewrite(out / "checkpoint.npz")  # not finished: refused
    assert cli.main(["redraw", str(out), "--quiet"]) == 2
    assert "has not finished" in capsys.readouterr().err
    (tmp_path / "foreign").mkdir()
    assert cli.main(["redraw", str(tmp_path / "foreign"), "--quiet"]) == 2
