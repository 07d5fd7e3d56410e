"""Safe to hand to a stranger: data safety, runs that stop, resumes that finish, honest ETAs.

Each test drives the package the way a user does (``fipy-granular ...``), in
process where it can and in a subprocess where signals or a second process
are the point.
"""

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fipy_granular.cli import main
from fipy_granular.io import load_checkpoint, read_pvd
from fipy_granular.run import job, progress

from tests.conftest import SMALL, cli, interrupt_after_frames


def one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ------------------------------------------------------------ data safety
def test_overwrite_never_deletes_a_foreign_directory(tmp_path, small, capsys):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("years of work")
    for extra in ([], ["--overwrite"]):
        assert main(["run", str(small), "-o", str(thesis), "--quiet", *extra]) == 2
        assert "not a fipy-granular output directory" in one_line_error(capsys)
    assert (thesis / "thesis.tex").read_text() == "years of work"
    assert sorted(p.name for p in thesis.iterdir()) == ["thesis.tex"]


def test_output_dot_in_a_working_directory_is_refused(tmp_path, small, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["run", str(small), "-o", ".", "--overwrite", "--quiet"]) == 2
    one_line_error(capsys)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "config.toml").exists()


def test_output_naming_a_file_is_refused(tmp_path, small, capsys):
    target = tmp_path / "results.txt"
    target.write_text("keep")
    assert main(["run", str(small), "-o", str(target), "--overwrite", "--quiet"]) == 2
    one_line_error(capsys)
    assert target.read_text() == "keep"


def test_overwrite_of_its_own_directory_keeps_the_users_files(small_run, small, capsys):
    out = small_run  # a finished run of SMALL
    (out / "my_notes.txt").write_text("notes on this run")
    assert main(["run", str(small), "-o", str(out), "--quiet"]) == 2  # exists: needs a flag
    assert "--overwrite" in one_line_error(capsys)
    assert main(["run", str(small), "-o", str(out), "--overwrite", "--quiet"]) == 0
    assert (out / "my_notes.txt").read_text() == "notes on this run"
    assert json.loads((out / "metrics.json").read_text())["steps"] > 0


def test_a_users_file_named_like_a_frame_stops_overwrite_and_resume(tmp_path, small, small_run,
                                                                    capsys):
    """The package's folder, a user's ``deposit_99999.vti`` in it: refused, and kept."""
    out = small_run  # a finished run of SMALL
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != ".fipy-granular.lock"}
    (out / "deposit_99999.vti").write_text("a frame the user made")
    for args in (["run", str(small), "-o", str(out), "--overwrite", "--quiet"],
                 ["run", "--resume", str(out), "--quiet"]):
        assert main(args) == 2
        text = one_line_error(capsys)
        assert "'deposit_99999.vti' named like its output, not written by fipy-granular" in text
    assert (out / "deposit_99999.vti").read_text() == "a frame the user made"
    assert {p.name: p.read_bytes() for p in out.iterdir()
            if p.name not in (".fipy-granular.lock", "deposit_99999.vti")} == before
    (out / "deposit_99999.vti").rename(tmp_path / "moved.vti")  # moved away: all is well
    assert main(["run", str(small), "-o", str(out), "--overwrite", "--quiet"]) == 0


def test_results_are_written_before_the_run_is_marked_complete(tmp_path, small, monkeypatch,
                                                               capsys, small_run_done):
    out = tmp_path / "out"
    import fipy_granular.geometries.silo.plotting as plotting

    def broken(*args, **kwargs):
        raise ZeroDivisionError("float division by zero")
    monkeypatch.setattr(plotting, "profiles_figure", broken)
    assert main(["run", str(small), "-o", str(out), "--quiet"]) == 1
    assert "profiles.png" in one_line_error(capsys)
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["complete"] is False  # the numbers are written, the run is not complete
    assert not (out / "profiles.png").exists()
    assert not [p for p in out.iterdir() if ".tmp" in p.name]  # no half-drawn picture left
    monkeypatch.undo()
    # --resume finishes a run whose results are missing, without stepping again
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    state2, meta2 = load_checkpoint(out / "checkpoint.npz")
    assert meta2["complete"] is True and state2["steps"] == state["steps"]
    m = json.loads((out / "metrics.json").read_text())
    m_ref = json.loads((small_run_done / "metrics.json").read_text())  # an uninterrupted run
    assert m["mass_balance"] == m_ref["mass_balance"] and m["layers"] == m_ref["layers"]
    assert (out / "profiles.png").stat().st_size > 0
    # and a complete run is not run again
    assert main(["run", "--resume", str(out), "--quiet"]) == 2
    assert "complete" in one_line_error(capsys)


# ------------------------------------------------------------ faults
def _enospc(real, path, data, *args, **kwargs):
    """Run the real verified write, with an OSError(ENOSPC) from the 'disk' where it falls."""
    import errno
    real_write = os.write

    def write(fd, buf):
        if str(path).endswith("deposit_00003.vti"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, buf)
    os.write = write
    try:
        return real(path, data, *args, **kwargs)
    finally:
        os.write = real_write


def test_a_failing_frame_write_keeps_the_last_good_files(tmp_path, small, monkeypatch, capsys):
    from fipy_granular.io import vtk
    out = tmp_path / "out"
    real = vtk.atomic_write_bytes
    # the disk fills up at the fourth frame: the real verified write meets ENOSPC
    monkeypatch.setattr(vtk, "atomic_write_bytes",
                        lambda path, data, *a, **k: _enospc(real, path, data, *a, **k))
    assert main(["run", str(small), "-o", str(out), "--quiet"]) == 1
    assert "ENOSPC" in one_line_error(capsys)
    assert [name for _, name in read_pvd(out / "deposit.pvd")] == \
        [f"deposit_{k:05d}.vti" for k in range(3)]
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["complete"] is False
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    monkeypatch.undo()
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    assert len(read_pvd(out / "deposit.pvd")) == 6


def test_crafted_checkpoint_is_refused_with_one_line(small_run, capsys):
    out = small_run  # a finished run of SMALL
    state, meta = load_checkpoint(out / "checkpoint.npz")
    meta["complete"] = False
    (out / "metrics.json").unlink()
    from fipy_granular.io import save_checkpoint
    crafted = {
        "top beyond the deposit": dict(state, top=np.full_like(state["top"], 10**9)),
        "negative top": dict(state, top=np.full_like(state["top"], -5)),
        "wrong shape": dict(state, h=state["h"][:-1]),
        "NaN": dict(state, R1=np.full_like(state["R1"], np.nan)),
        "inconsistent books": dict(state, colvol=state["colvol"] * 2),
        "surface off the deposit": dict(state, h=state["h"] + 1.0),
    }
    for why, bad in crafted.items():
        save_checkpoint(out / "checkpoint.npz", bad, meta)
        assert main(["run", "--resume", str(out), "--quiet"]) == 2, why
        one_line_error(capsys)
    for why, bad_meta in {"frames not this run's": dict(meta, frames=[0.0, 1e300]),
                          "frames not a list": dict(meta, frames="x" * 10**5),
                          "wall time": dict(meta, wall_time=-1)}.items():
        save_checkpoint(out / "checkpoint.npz", state, bad_meta)
        assert main(["run", "--resume", str(out), "--quiet"]) == 2, why
        assert len(one_line_error(capsys)) < 400


def test_two_runs_on_one_directory(tmp_path, capsys):
    cfg = tmp_path / "long.toml"
    cfg.write_text(SMALL.replace("rise = 6.0", "rise = 400.0").replace("frames = 5",
                                                                       "frames = 400"))
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run", str(cfg), "-o",
                              str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while not (out / "checkpoint.npz").exists() and time.time() < deadline:
            time.sleep(0.05)
        assert first.poll() is None
        for args in (["run", str(cfg), "-o", str(out), "--overwrite"],
                     ["run", "--resume", str(out)], ["run", str(cfg), "-o", str(out)]):
            # the second run: in process (another process than the live run's, as a user's
            # second command is; python -m fipy_granular exits with main's status)
            assert main([*args, "--quiet"]) == 2, args
            assert "in use" in one_line_error(capsys)
        assert first.poll() is None  # the live run was left alone
        # (the refusals take milliseconds in process: let the live run step before the signal)
        # (its second frame is laid after stepping)
        while not (out / "deposit_00001.vti").exists() and first.poll() is None \
                and time.time() < deadline + 60:
            time.sleep(0.05)
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert first.returncode == 130
    before = load_checkpoint(out / "checkpoint.npz")[0]["steps"]
    assert before > 0
    assert "rise = 400.0" in (out / "config.toml").read_text()  # never a mixed directory


# ------------------------------------------------------------ runs that stop
RESUME = SMALL.replace("frames = 5", "frames = 20\ncheckpoint_seconds = 0.0").replace(
    "nx = 60", "nx = 300").replace("rise = 6.0", "rise = 10.0")


def test_a_resumed_run_has_exactly_the_frames_of_an_uninterrupted_one(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(RESUME + "pictures = false\n")  # no check here reads a picture
    ref = tmp_path / "ref"  # uninterrupted: in process (the same compiled loop)
    assert main(["run", str(cfg), "-o", str(ref), "--quiet"]) == 0
    out = tmp_path / "out"
    status = interrupt_after_frames(cfg, out, 6, signal.SIGINT, poll=0.005)
    assert status == 130
    assert main(["run", "--resume", str(out), "--quiet"]) == 0  # in process
    assert read_pvd(out / "deposit.pvd") == read_pvd(ref / "deposit.pvd")
    assert read_pvd(out / "surface.pvd") == read_pvd(ref / "surface.pvd")
    a, b = load_checkpoint(out / "checkpoint.npz")[0], load_checkpoint(ref / "checkpoint.npz")[0]
    assert a["steps"] == b["steps"]
    np.testing.assert_array_equal(a["vol1"], b["vol1"])


def test_sigterm_is_honoured_within_seconds_whatever_the_size(tmp_path):
    """nx = 40000: one chunk of the old 5000 steps took about 14 s here."""
    cfg = tmp_path / "big.toml"
    cfg.write_text("""
[silo]
length = 1000.0
nx = 40000
ny = 10
[run]
rise = 1.0
frames = 2
vtk = false
pictures = false
""")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run", str(cfg), "-o",
                             str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(3.0)  # well into the stepping
    assert proc.poll() is None
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    waited = time.monotonic() - sent
    assert proc.returncode == 130 and "--resume" in err
    assert waited < 3.0, waited
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert state["t"] > 0 and state["steps"] > 0 and meta["complete"] is False


def test_eta_is_right_within_a_factor_two_from_the_first_update(tmp_path, monkeypatch):
    monkeypatch.setattr(progress, "_LOG_SECONDS", 0.5)
    cfg = tmp_path / "c.toml"
    # about 4 s of stepping here (900 cells, 67,000 steps)
    cfg.write_text(SMALL.replace("nx = 60", "nx = 900").replace("length = 30.0", "length = 90.0")
                   .replace("rise = 6.0", "rise = 2.0") + "pictures = false\nvtk = false\n")
    stream = io.StringIO()
    stream.isatty = lambda: False
    from fipy_granular.config import load
    start = time.monotonic()
    result = job.run_job(load(cfg), output=tmp_path / "out", stream=stream)
    total = time.monotonic() - start
    lines = [ln for ln in stream.getvalue().splitlines() if ln.startswith("[fipy-granular]")]
    assert len(lines) >= 3, lines
    first = lines[0]
    elapsed = float(first.split(" s elapsed")[0].split(", ")[-1])
    left = float(first.split("~")[1].split(" s left")[0])
    actual = result["elapsed_s"] - elapsed
    assert 0.5 * actual <= left <= 2.0 * actual, (left, actual, first)
    # "elapsed" of the last line and the done line's elapsed agree
    last_elapsed = float(lines[-1].split(" s elapsed")[0].split(", ")[-1])
    assert "(100%)" in lines[-1] and abs(last_elapsed - result["elapsed_s"]) < 1.0
    assert result["elapsed_s"] <= total


# ------------------------------------------------------------ refusals before starting
def test_dry_run_prints_the_estimate_and_writes_nothing(tmp_path, small, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(small), "--dry-run"]) == 0
    text = capsys.readouterr().out
    for word in ("cells", "steps", "memory", "disk", "expected time", "per cell and step"):
        assert word in text, word
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.toml"]


def test_dry_run_time_is_right_within_a_factor_two_in_a_fresh_process(tmp_path):
    """The dry run's cost per cell and step against the run's own, each in a new process.

    (The measurement once timed the kernels' compilation or loading: a new process was told
    500 times the real time.)  The dry run gets an empty compile cache, so that it compiles
    the kernels itself; about 4 s of stepping: the cost is measured on that scale.
    """
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL.replace("nx = 60", "nx = 900").replace("length = 30.0", "length = 90.0")
                   .replace("rise = 6.0", "rise = 2.0") + "pictures = false\nvtk = false\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    dry = subprocess.run([sys.executable, "-m", "fipy_granular", "run", str(cfg), "--dry-run"],
                         capture_output=True, text=True, timeout=300, env=env)
    assert (tmp_path / "numba").is_dir()  # compiled there
    assert dry.returncode == 0, dry.stderr
    line = next(ln for ln in dry.stdout.splitlines() if ln.startswith("expected time"))
    predicted = float(line.split("(")[1].split(" ns per cell")[0]) * 1e-9
    out = tmp_path / "out"
    run = cli("run", str(cfg), "-o", str(out), "--quiet")
    assert run.returncode == 0, run.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    actual = metrics["wall_time_s"] / metrics["steps"] / 900  # the stepping alone
    assert 0.5 * actual <= predicted <= 2.0 * actual, (predicted, actual)


def test_steady_prints_a_summary_and_json_on_request(capsys, tmp_path):
    assert main(["steady", "--preset", "case-b"]) == 0
    text = capsys.readouterr().out
    assert "phi1" in text and "deg" in text and not text.lstrip().startswith("{")
    assert main(["steady", "--preset", "case-b", "--json"]) == 0
    assert "phi1" in json.loads(capsys.readouterr().out)
    assert main(["steady", "--plot", str(tmp_path / "missing" / "x.png")]) == 2
    assert "does not exist" in one_line_error(capsys)


def test_sweeps_refuse_foreign_directories_and_a_second_sweep(tmp_path):
    from fipy_granular import sweep
    from fipy_granular.errors import OutputError
    from fipy_granular.io.outdir import OutputDirectory
    spec = {"base": {"silo": {"length": 20.0, "nx": 20}, "run": {"rise": 1.0, "frames": 2,
                                                                  "vtk": False,
                                                                  "pictures": False}},
            "axes": {"mixture.lam": [4.0]}}
    foreign = tmp_path / "data"
    foreign.mkdir()
    (foreign / "measurements.csv").write_text("1,2,3")
    with pytest.raises(OutputError, match="not a fipy-granular output directory"):
        sweep(spec, output=foreign, workers=1, progress=False)
    assert sorted(p.name for p in foreign.iterdir()) == ["measurements.csv"]
    own = tmp_path / "study"
    with OutputDirectory(own, "new", kind="sweep"):  # a live sweep holds the directory
        with pytest.raises(OutputError, match="in use"):
            sweep(spec, output=own, workers=1, progress=False)


def test_the_closing_line_of_runs_and_resumes_without_quiet(tmp_path, small, capsys):
    """What a user sees without --quiet: the done line, for a new run and for a resume."""
    out = tmp_path / "out"
    assert main(["run", str(small), "-o", str(out)]) == 0
    done = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("done:")]
    assert len(done) == 1 and "layer pairs at x = 15 d" in done[0] and str(out) in done[0]
    state, meta = load_checkpoint(out / "checkpoint.npz")
    (out / "metrics.json").unlink()
    from fipy_granular.io import save_checkpoint
    save_checkpoint(out / "checkpoint.npz", state, dict(meta, complete=False))
    assert main(["run", "--resume", str(out)]) == 0
    assert "done:" in capsys.readouterr().out


def test_large_runs_write_one_small_xdmf_series_that_resumes_exactly(tmp_path):
    """run.output = "xdmf", float32, the lab fields: a killed run resumes to the same index."""
    from fipy_granular.io import read_series
    cfg = tmp_path / "x.toml"
    cfg.write_text(RESUME + 'output = "xdmf"\nprecision = "float32"\nfields = "lab"\n'
                   'pictures = false\n')
    ref, out = tmp_path / "ref", tmp_path / "out"
    assert main(["run", str(cfg), "-o", str(ref), "--quiet"]) == 0  # in process
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run", str(cfg), "-o",
                             str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:
            if len(load_checkpoint(out / "checkpoint.npz")[1]["frames"]) >= 6:
                break
        except Exception:  # noqa: BLE001 - not written yet
            pass
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert main(["run", "--resume", str(out), "--quiet"]) == 0  # in process
    assert (out / "deposit.xdmf").read_text() == (ref / "deposit.xdmf").read_text()
    _, _, frames = read_series(out / "deposit.xdmf")
    _, _, ref_frames = read_series(ref / "deposit.xdmf")
    assert [t for t, _ in frames] == [t for t, _ in ref_frames] and len(frames) == 21
    for (_, a), (_, b) in zip(frames, ref_frames):
        assert a["phi1"].dtype == np.float32 and set(a) == {"phi1", "fill", "t_laid"}
        np.testing.assert_array_equal(a["phi1"], b["phi1"])
    assert not list(out.glob("deposit_*.vti"))


def test_a_run_whose_output_cannot_fit_on_the_disk_is_refused(tmp_path, small, capsys,
                                                               monkeypatch):
    import shutil
    from collections import namedtuple
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9 - 10**5, 10**5))
    out = tmp_path / "out"
    assert main(["run", str(small), "-o", str(out), "--quiet"]) == 2
    err = one_line_error(capsys)
    assert "run.frames = 5" in err and "GB free" in err and "--force" in err
    assert not out.exists()


def test_force_runs_past_the_disk_estimate(tmp_path, small, capsys, monkeypatch):
    """The disk estimate is an upper bound (uncompressed frames): ``--force`` runs anyway (a
    stranger's probe: a run of 36 MB refused on 63 MB free, with no way past it)."""
    import shutil
    from collections import namedtuple
    real = shutil.disk_usage
    usage = namedtuple("usage", "total used free")
    checked = []

    def tiny(path):  # the check's call sees a nearly full disk; nothing else asks
        checked.append(path)
        return usage(10**9, 10**9 - 10**5, 10**5)
    monkeypatch.setattr(shutil, "disk_usage", tiny)
    out = tmp_path / "out"
    assert main(["run", str(small), "-o", str(out), "--quiet", "--force"]) == 0, \
        capsys.readouterr().err
    monkeypatch.setattr(shutil, "disk_usage", real)
    assert not checked and (out / "metrics.json").is_file()


def test_the_python_api_never_writes_into_a_foreign_folder(tmp_path):
    from fipy_granular import Silo, presets
    from fipy_granular.errors import OutputError
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "deposit.pvd").write_text("my own file")
    silo = Silo(presets.stratification(), 20.0, 40, 40.0, 80, feed=(0.5, 0.5))
    with pytest.raises(OutputError, match="not a fipy-granular output directory") as exc:
        silo.run(until=20.0, output=mine, every=10.0)
    assert "overwrite=True cannot help" in str(exc.value) and "--" not in str(exc.value)
    assert (mine / "deposit.pvd").read_text() == "my own file"
    new = tmp_path / "run"
    silo.run(until=20.0, output=new, every=10.0)
    assert (new / ".fipy-granular").is_file() and len(read_pvd(new / "deposit.pvd")) == 3
    assert main(["info", str(new)]) == 2  # a series, not a CLI run (no config.toml): one line


def test_the_python_api_replaces_an_earlier_run_only_when_asked_and_holds_the_lock(
        tmp_path, small, small_run):
    """An earlier run's folder: refused without ``overwrite=True``; while a model writes a
    folder, the command line is kept out of it (the lock is held)."""
    from fipy_granular import Silo, presets
    from fipy_granular.errors import OutputError
    out = small_run  # a finished run of SMALL
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != ".fipy-granular.lock"}
    silo = Silo(presets.stratification(), 20.0, 40, 40.0, 80, feed=(0.5, 0.5))
    with pytest.raises(OutputError) as exc:
        silo.run(until=20.0, output=out, every=10.0)
    assert "holds an earlier fipy-granular run; pass overwrite=True to replace it" in str(exc.value)
    assert {p.name: p.read_bytes() for p in out.iterdir()
            if p.name != ".fipy-granular.lock"} == before
    silo.run(until=20.0, output=out, every=10.0, overwrite=True)
    assert not (out / "metrics.json").exists() and len(read_pvd(out / "deposit.pvd")) == 3
    # the model keeps the folder's lock: a run from another process is refused there
    busy = cli("run", str(small), "-o", str(out), "--overwrite", "--quiet")
    assert busy.returncode == 2 and "in use by another fipy-granular process" in busy.stderr
    silo.run(until=40.0, output=out, every=10.0)  # the same model continues its series
    assert len(read_pvd(out / "deposit.pvd")) == 5


def test_version(capsys):
    import fipy_granular
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"fipy-granular {fipy_granular.__version__}"


def test_pictures_are_never_drawn_through_a_planted_link(tmp_path):
    """A link planted under a predictable temporary name is not written through.

    (Pictures were drawn into ``.<name>.<pid>.tmp.png``: a link planted there made a
    ``--resume`` write the picture over a file outside the output directory.)
    """
    import fipy_granular as fg
    from fipy_granular.io import OutputDirectory
    silo = fg.Silo(fg.presets.case_b(), 10.0, 10, 20.0, 10)
    out = tmp_path / "out"
    victim = tmp_path / "victim.png"
    victim.write_text("precious")
    with OutputDirectory(out, "new"):
        (out / f".deposit.png.{os.getpid()}.tmp.png").symlink_to(victim)

        def draw(model, path):
            Path(path).write_bytes(b"\x89PNG picture")
        job._draw(silo, out, [("deposit.png", draw)])
    assert victim.read_text() == "precious"
    assert (out / "deposit.png").read_bytes() == b"\x89PNG picture"
    assert not (out / "deposit.png").is_symlink()
    # a temporary file swapped for a link while the picture is drawn is not renamed in
    def swap(model, path):
        os.unlink(path)
        os.symlink(victim, path)
    with pytest.raises(job.WriteError, match="was replaced by something else"):
        job._draw(silo, out, [("profiles.png", swap)])
    assert victim.read_text() == "precious" and not (out / "profiles.png").exists()


def test_the_command_line_starts_without_numba_fipy_or_numpy():
    """The package's names load when first used: the command line is up in milliseconds."""
    code = ("import sys, fipy_granular, fipy_granular.cli; "
            "print(sorted(m for m in ('numba', 'fipy', 'scipy', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "[]", (out.stdout, out.stderr)


@pytest.mark.parametrize("delay", [0.3, 0.8])  # past Python's own start-up
def test_ctrl_c_while_the_libraries_load_gives_one_line_not_a_traceback(tmp_path, small, delay):
    """SIGINT while numba, FiPy and the kernels load (before any stepping): exit 130."""
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run", str(small), "-o",
                             str(tmp_path / "out"), "--quiet"], stderr=subprocess.PIPE,
                            text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err
    # 0: it had finished already.  -SIGINT: the CLI caught the interrupt and returned 130, but
    # the signal struck inside a library's start-up code run through PyRun_String, and
    # CPython keeps such an interrupt flagged as unhandled and ends the process by SIGINT
    # (seen once in 30 under a loaded machine); a shell shows both as status 130.
    assert proc.returncode in (0, 130, -signal.SIGINT), (proc.returncode, err)
    assert len(err.strip().splitlines()) <= 1
    if proc.returncode == -signal.SIGINT:
        assert err.strip() == "interrupted", err


def test_pictures_get_the_mode_of_every_other_file(tmp_path, small):
    """Readable as the run's other files are (mkstemp makes its files 0600)."""
    out = tmp_path / "out"
    old = os.umask(0o022)
    try:
        assert main(["run", str(small), "-o", str(out), "--quiet"]) == 0
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in out.iterdir()
             if not p.name.startswith(".")}
    assert modes["deposit.png"] == modes["profiles.png"] == modes["metrics.json"] == 0o644, modes


def test_the_command_line_in_python_leaves_sigint_as_it_found_it(tmp_path, small):
    """main() ignores a late Ctrl-C while it reports, then puts the handler back (an ignored
    SIGINT is inherited by the processes started later: a sweep could not be stopped)."""
    before = signal.getsignal(signal.SIGINT)
    assert main(["run", str(small), "-o", str(tmp_path / "out")]) == 0
    assert signal.getsignal(signal.SIGINT) is before


def test_the_command_line_runs_in_a_thread(tmp_path, small):
    """Signals belong to the main thread: main() in another one still finishes with 0."""
    import threading
    status = []
    worker = threading.Thread(target=lambda: status.append(
        main(["run", str(small), "-o", str(tmp_path / "out"), "--quiet"])))
    worker.start()
    worker.join(120)
    assert status == [0]
