"""A discharge's output stands alone, and a fill followed by its discharge in one config
fills exactly as the fill alone (docs/model.md, section 5.4; issue 17's probes)."""

import json
import shutil
import time

import numpy as np
import pytest

from fipy_granular.cli import main
from fipy_granular.config.api import resolve
from fipy_granular.errors import ConfigError
from fipy_granular.io import load_checkpoint, read_pvd
from fipy_granular.run import job
from fipy_granular.run.job import Interrupted, run_job

#: a silo 12 d wide, 3 d of rise: a fill of about a second, a discharge of 52 x 24 cells
SMALL = {"silo": {"length": 12.0, "nx": 24},
         "run": {"rise": 3.0, "frames": 2, "vtk": False, "pictures": False}}
#: a fill and its discharge in one config (the fill as SEQ_FILL alone)
SEQ_FILL = {"silo": {"length": 30.0, "nx": 60},
            "run": {"rise": 6.0, "frames": 5, "vtk": True, "pictures": False}}
SEQ = {**SEQ_FILL, "discharge": {"outlet_width": 6.0}}


class _StopAfter(job.Controller):
    """The job's controller, stopped (as by a signal) once 3 frames are written."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.add_frame_handler(lambda m, k: self.request_stop("test") if k == 2 else None)


@pytest.fixture(scope="module")
def small_fill(tmp_path_factory):
    out = tmp_path_factory.mktemp("small") / "fill"
    run_job(SMALL, output=out, quiet=True)
    return out


def _quick(fill):
    """A discharge of ``fill`` without frames or pictures."""
    return {"discharge": {"fill": str(fill)}, "run": {"vtk": False, "pictures": False}}


def _same_checkpoints(a, b):
    sa, sb = load_checkpoint(a / "checkpoint.npz")[0], load_checkpoint(b / "checkpoint.npz")[0]
    assert sorted(sa) == sorted(sb)
    for k in sb:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)


def test_a_finished_discharge_stands_alone_once_its_fill_is_gone(small_fill, tmp_path, capsys):
    """info and redraw of a finished discharge read its own directory only: with the fill's
    directory moved away (a probe's: both failed, 'no such directory', exit 2)."""
    fill = tmp_path / "fill"
    shutil.copytree(small_fill, fill)
    out = tmp_path / "dis"
    run_job({**_quick(fill), "run": {"vtk": False}}, output=out, quiet=True)
    assert main(["info", str(out)]) == 0
    want = capsys.readouterr().out
    picture = (out / "discharge.png").read_bytes()
    fill.rename(tmp_path / "moved")
    assert main(["info", str(out)]) == 0, capsys.readouterr().err
    assert capsys.readouterr().out == want  # the same lines, the fill's path as configured
    assert main(["redraw", str(out), "--quiet"]) == 0, capsys.readouterr().err
    assert (out / "discharge.png").read_bytes() == picture
    shutil.rmtree(tmp_path / "moved")
    assert main(["info", str(out)]) == 0
    assert "complete at" in capsys.readouterr().out


def test_an_interrupted_discharge_resumes_bit_for_bit_without_its_fill(small_fill, tmp_path,
                                                                       monkeypatch):
    """Stopped after 3 of its 9 frames, its fill's directory deleted, then resumed from its
    own directory: the final checkpoint equals an uninterrupted run's, bit for bit."""
    fill, ref, out = tmp_path / "fill", tmp_path / "ref", tmp_path / "out"
    shutil.copytree(small_fill, fill)
    cfg = {"discharge": {"fill": str(fill), "outlet_width": 6.0},
           "run": {"pictures": False, "vtk": False, "frames": 8}}
    run_job(cfg, output=ref, quiet=True)
    monkeypatch.setattr(job, "Controller", _StopAfter)
    with pytest.raises(Interrupted):
        run_job(cfg, output=out, quiet=True)
    monkeypatch.undo()
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert not meta["complete"] and len(meta["frames"]) == 3 and state["steps"] > 0
    shutil.rmtree(fill)
    twin = tmp_path / "twin"  # the same stopped run, resumed through the discharge command
    shutil.copytree(out, twin)
    run_job(None, output=out, resume=True, quiet=True)
    _same_checkpoints(out, ref)  # the deposit, the rolling layers, the outlet's record
    assert main(["discharge", str(fill), "-o", str(twin), "--resume", "--quiet"]) == 0
    _same_checkpoints(twin, ref)


def test_the_printed_resume_command_resumes_a_discharge_started_with_options(
        small_fill, tmp_path, monkeypatch, capsys):
    """``discharge RUN -o OUT --outlet-width 6`` stopped: the command it prints, ``discharge
    RUN -o OUT --resume`` without the option, resumes OUT's own config with RUN still there
    (a stranger's probe: 'made by a different config', exit 2), bit for bit."""
    fill, ref, out = tmp_path / "fill", tmp_path / "ref", tmp_path / "out"
    shutil.copytree(small_fill, fill)
    args = ["discharge", str(fill), "--outlet-width", "6", "--quiet"]
    assert main([*args, "-o", str(ref)]) == 0
    monkeypatch.setattr(job, "Controller", _StopAfter)
    assert main([*args, "-o", str(out)]) == 130
    monkeypatch.undo()
    assert f"fipy-granular discharge {fill} -o {out} --resume" in capsys.readouterr().err
    assert not load_checkpoint(out / "checkpoint.npz")[1]["complete"]
    assert main(["discharge", str(fill), "-o", str(out), "--resume", "--quiet"]) == 0
    _same_checkpoints(out, ref)


def test_a_resume_through_the_discharge_command_names_the_moved_fill(small_fill, tmp_path,
                                                                     capsys):
    """With an option (a config to compare with OUT's) the gone RUN is read, and named;
    without, a finished OUT says so."""
    fill, out = tmp_path / "fill", tmp_path / "out"
    shutil.copytree(small_fill, fill)
    run_job(_quick(fill), output=out, quiet=True)
    shutil.rmtree(fill)
    capsys.readouterr()
    assert main(["discharge", str(fill), "-o", str(out), "--resume", "--quiet",
                 "--outlet-width", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: discharge.fill = "), err
    assert main(["discharge", str(fill), "-o", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "that run is complete" in err, err


def test_a_broken_copy_of_the_fill_is_one_line(small_fill, tmp_path, capsys):
    fill, out = tmp_path / "fill", tmp_path / "out"
    shutil.copytree(small_fill, fill)
    run_job(_quick(fill), output=out, quiet=True)
    shutil.rmtree(fill)
    (out / "fill.npz").write_bytes(b"not a zip")
    capsys.readouterr()
    assert main(["info", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "fill.npz" in err and "discharge.fill" in err, err


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    """The fill alone and the fill followed by its discharge, each run to its end."""
    base = tmp_path_factory.mktemp("seq")
    alone = run_job(SEQ_FILL, output=base / "alone", quiet=True)
    both = run_job(SEQ, output=base / "both", quiet=True)
    return base / "alone", alone, base / "both", both


def test_the_fill_of_a_sequence_is_the_fill_alone_bit_for_bit(sequence):
    """The fill's part steps as the fill alone (a probe's: 1357 steps against 1336, its
    frames spaced over the whole run): the same steps, the same deposit bit for bit."""
    alone_dir, alone, both_dir, both = sequence
    a = load_checkpoint(alone_dir / "checkpoint.npz")[0]
    b = load_checkpoint(both_dir / "checkpoint.npz")[0]
    assert int(b["fill_steps"]) == int(a["steps"]) == alone["steps"] == both["fill"]["steps"]
    for k in a:
        np.testing.assert_array_equal(b["fill_" + k], a[k], err_msg=k)


def test_the_fill_of_a_sequence_writes_its_frames_and_metrics_as_alone(sequence):
    """Frames at the fill alone's times (one at its end), then 5 equal parts of the
    discharge; the fill's rise rate measured as alone (it was null)."""
    alone_dir, alone, both_dir, both = sequence
    t_alone = [t for t, _ in read_pvd(alone_dir / "deposit.pvd")]
    t_both = [t for t, _ in read_pvd(both_dir / "deposit.pvd")]
    n = SEQ["run"]["frames"]
    assert len(t_alone) == n + 1 and t_both[:n + 1] == t_alone
    t_fill, t_end = t_alone[-1], both["t"]
    np.testing.assert_allclose(np.diff(t_both[n:]), (t_end - t_fill) / n, rtol=1e-12)
    assert len(t_both) == 2 * n + 1
    assert both["fill"]["rise_rate"]["measured"] is not None
    # every metric of the fill as alone (its layers, front, rise rate, books), but the times
    # of the computer and the config's hash
    mine = {k: v for k, v in alone.items()
            if k not in ("wall_time_s", "elapsed_s", "config_hash", "units")}
    assert mine and {k: both["fill"][k] for k in mine} == mine


def test_the_closing_line_counts_the_jobs_steps(sequence, tmp_path, capsys):
    """The closing line said 595 steps (the discharge's) for a job of 1952."""
    _, alone, _, both = sequence
    assert both["steps"] == both["fill"]["steps"] + both["discharge_steps"]
    assert both["fill"]["steps"] == alone["steps"] and both["discharge_steps"] > 0
    path = tmp_path / "seq.toml"
    path.write_text('[silo]\nlength = 30.0\nnx = 60\n[run]\nrise = 6.0\nframes = 5\n'
                    'vtk = false\npictures = false\n[discharge]\noutlet_width = 6.0\n')
    assert main(["run", str(path), "-o", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().out + capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("done:"))
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert line.startswith(f"done: {m['steps']} steps") and m["steps"] == both["steps"]
    assert f"{m['fill']['steps']} of the fill, {m['discharge_steps']} of the discharge" in line


def test_the_dry_run_of_a_sequence_times_warm_discharge_kernels(monkeypatch):
    """A cold cache made the dry run time the discharge's kernels while they compiled (20x
    too long).  Its first call made 2 s slower (as a compile): the estimate stays that of
    warm kernels, within 0.5 s (the whole run steps in about 0.2 s here)."""
    from fipy_granular.geometries.discharge import model as dmodel
    from fipy_granular.run.report import dry_run
    cfg = {**SEQ, "run": {**SEQ["run"], "vtk": False}}

    def expected(lines):
        line = next(x for x in lines if x.startswith("expected time: about "))
        return float(line.split("about ")[1].split(" s ")[0].replace(",", "")), line
    warm, _ = expected(dry_run(cfg))
    real = dmodel.advance_discharge
    calls = []

    def first_call_slow(*args):
        if not calls:
            time.sleep(2.0)
        calls.append(1)
        return real(*args)
    monkeypatch.setattr(dmodel, "advance_discharge", first_call_slow)
    cold, line = expected(dry_run(cfg))
    assert calls and abs(cold - warm) < 0.5, (cold, warm, line)
    assert "the fill: " in line and "the discharge: " in line


@pytest.mark.parametrize("key, value", [("beverloo_c", 0.5), ("beverloo_k", 2.0)])
def test_a_given_rate_and_a_beverloo_key_are_refused_naming_both(key, value):
    with pytest.raises(ConfigError, match=rf"^discharge\.rate = 3\.0 and discharge\.{key} = "):
        resolve({**SEQ, "discharge": {"outlet_width": 6.0, "rate": 3.0, key: value}})
    cfg = resolve({**SEQ, "discharge": {"outlet_width": 6.0, "rate": 3.0}})
    assert cfg["discharge"]["beverloo_c"] is None and cfg["discharge"]["beverloo_k"] is None
    cfg = resolve({**SEQ, "discharge": {"outlet_width": 6.0, key: value}})
    assert cfg["discharge"][key] == value


def test_a_given_rate_and_beverloo_c_on_the_command_line_is_one_line(tmp_path, capsys):
    path = tmp_path / "both.toml"
    path.write_text('[silo]\nlength = 30.0\nnx = 60\n[discharge]\nrate = 3.0\n'
                    'beverloo_c = 0.5\n')
    assert main(["run", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "discharge.rate" in err and "beverloo_c" in err
    assert not (tmp_path / "o").exists()


def test_a_cylinders_discharge_stands_alone_too(tmp_path, capsys):
    """A cylinder's fill (its rings remapped from the axis, its spout radius) copied into the
    discharge's directory: info and redraw with the fill deleted."""
    fill, out = tmp_path / "fill", tmp_path / "dis"
    run_job({"cylinder": {"radius": 12.0, "nr": 12, "spout_radius": 2.0},
             "run": {"rise": 3.0, "frames": 1, "vtk": False, "pictures": False}},
            output=fill, quiet=True)
    run_job(_quick(fill), output=out, quiet=True)
    assert main(["info", str(out)]) == 0
    want = capsys.readouterr().out
    assert "R_0 = 5 d on the axis" in want
    shutil.rmtree(fill)
    assert main(["info", str(out)]) == 0 and capsys.readouterr().out == want
    assert main(["redraw", str(out), "--quiet"]) == 0


@pytest.mark.parametrize("rate", [10.0, 1.0, 0.1])
def test_the_dry_runs_steps_follow_a_low_rate(small_fill, tmp_path, rate):
    """At a low rate the surface flow's step, not the advection's, sets the steps (a
    stranger's probe: 450 estimated at every rate, 597, 1,198 and 8,880 taken). The estimate
    lets grains roll throughout; this small fill's surface rests part of the time (3.6x
    fewer steps at rate 0.1; 0.9-1.2x in the probe's 30 d silo): within 4x both ways."""
    from fipy_granular.config.api import estimate
    cfg = {"discharge": {"fill": str(small_fill), "outlet_width": 6.0, "rate": rate},
           "run": {"vtk": False, "pictures": False}}
    want = estimate(resolve(cfg))["steps"]
    got = run_job(cfg, output=tmp_path / "out", quiet=True)["steps"]
    assert 1 / 4 <= want / got <= 4, (want, got)


def test_a_discharge_that_cannot_finish_is_refused_naming_the_rate(small_fill):
    """``beverloo_c = 1e-9``: a rate of 1e-8 v d and some 1e11 steps, refused up front (it ran
    for ten minutes and more)."""
    with pytest.raises(ConfigError) as info:
        resolve({"discharge": {"fill": str(small_fill), "beverloo_c": 1e-9}})
    msg = str(info.value)
    assert "\n" not in msg and "time steps, more than 2e+09" in msg and "discharge.rate" in msg
