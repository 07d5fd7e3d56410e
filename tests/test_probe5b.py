"""The stranger's probe of this session (issue 18, "expect to be probed"), the lead's share:
a denormal discharge rate, a run of 1e-300 / gamma, ``run(until=0)``, ``overwrite="no"`` and
a step key of 1e-320.  Each gave a traceback, a wrong answer or the wrong key."""

import json
import math

import pytest

import fipy_granular as fg
from fipy_granular.cli import main
from fipy_granular.config.api import resolve
from fipy_granular.errors import ConfigError, ParameterError
from fipy_granular.geometries.base import rise_rate
from fipy_granular.run.job import run_job


@pytest.fixture(scope="module")
def fill(tmp_path_factory):
    out = tmp_path_factory.mktemp("fill") / "run"
    run_job({"silo": {"length": 20.0, "nx": 40}, "run": {"rise": 3.0, "frames": 2,
                                                         "vtk": False, "pictures": False}},
            output=out, quiet=True)
    return out


@pytest.mark.parametrize("dry", [True, False])
def test_a_denormal_discharge_rate_is_one_line(fill, tmp_path, capsys, dry):
    """``--rate 1e-320``: OverflowError (ceil of an infinite step count) before."""
    argv = ["discharge", str(fill), "-o", str(tmp_path / "d"), "--rate", "1e-320"]
    assert main(argv + (["--dry-run"] if dry else [])) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        "error: discharge.rate = 1e-320: the run would take inf time steps"), err
    assert not (tmp_path / "d").exists()


def test_a_run_of_1e_300_over_gamma_finishes_and_measures_no_rise_rate_nonsense(tmp_path):
    """The rise rate's fit of times 1e-300 apart raised LinAlgError (SVD did not converge)
    at the end of the run, and again at every --resume."""
    metrics = run_job({"silo": {"length": 20.0, "nx": 40},
                       "run": {"duration": 1e-300, "frames": 4, "vtk": False,
                               "pictures": False}}, output=tmp_path / "o", quiet=True)
    assert metrics["steps"] > 0
    # in 1e-300 / gamma the surface moves by less than its last bit: no rise measured
    assert metrics["rise_rate"]["measured"] == 0.0
    json.loads((tmp_path / "o" / "metrics.json").read_text())
    # the fit itself: a straight line rising 2 per 1e-300 of time, slope 2e300
    slope, _ = rise_rate([(k * 1e-300, 2.0 * k) for k in range(5)], 4e-300)
    assert slope == pytest.approx(2e300, rel=1e-12)
    # ordinary times: the fit as before, bit for bit (np.polyfit on the times)
    import numpy as np
    pts = [(10.0 * k, 0.3 * k + 0.01 * k * k) for k in range(8)]
    tail = np.array([p for p in pts if p[0] >= 0.75 * 70.0]).T
    assert rise_rate(pts, 70.0)[0] == float(np.polyfit(tail[0], tail[1], 1)[0])


@pytest.mark.parametrize("build", [
    lambda: fg.Silo(fg.presets.stratification(), 20.0),
    lambda: fg.CylindricalSilo(fg.presets.stratification(), 10.0),
    lambda: fg.Drum(fg.presets.stratification(), 10.0)], ids=["silo", "cylinder", "drum"])
def test_run_until_the_current_time_is_refused_as_a_duration_of_zero(build):
    """``run(until=0.0)`` at t = 0 raised ZeroDivisionError in frame_times; the configs
    refuse ``run.duration = 0``."""
    with pytest.raises(ParameterError, match=r"^until = 0\.0: the time from t = 0 must lie "
                                             r"in \[1e-300, 1e\+10\]"):
        build().run(until=0.0)


def test_overwrite_takes_true_or_false_only(tmp_path):
    """``overwrite="no"`` replaced an earlier run (a non-empty string is true)."""
    mix = fg.presets.stratification()
    out = tmp_path / "o1"
    fg.Silo(mix, 20.0, nx=40).run(until=2.0, output=out, every=1.0)
    before = sorted(p.name for p in out.iterdir())
    stamp = (out / "deposit.pvd").stat().st_mtime_ns
    with pytest.raises(ParameterError, match=r"^overwrite = 'no': must be True or False$"):
        fg.Silo(mix, 20.0, nx=40).run(until=2.0, output=out, every=1.0, overwrite="no")
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / "deposit.pvd").stat().st_mtime_ns == stamp


@pytest.mark.parametrize("key,extra", [("fast_cfl", {}), ("fast_uphill", {}),
                                       ("cfl", {"stepping": "reference"}),
                                       ("gamma_dt", {"stepping": "reference"})])
def test_a_step_key_that_makes_the_steps_infinite_is_the_one_named(key, extra):
    """``run.fast_cfl = 1e-320`` was blamed on run.rise (every factor inf / inf = NaN)."""
    with pytest.raises(ConfigError, match=rf"^run\.{key} = 1e-320: the run would take about "
                                          rf"inf time steps, .* \(raise run\.{key}\)$"):
        resolve({"run": {key: 1e-320, **extra}})


@pytest.mark.parametrize("raw,key", [
    ({"cylinder": {"radius": 20.0}, "run": {"fast_cfl": 1e-320}}, "run.fast_cfl"),
    ({"drum": {"radius": 20.0}, "run": {"cfl": 1e-320}}, "run.cfl"),
    ({"drum": {"radius": 20.0}, "run": {"stepping": "fast", "fast_uphill": 1e-320}},
     "run.fast_uphill")])
def test_the_cylinder_and_drum_name_an_infinite_estimates_step_key(raw, key):
    """An OverflowError (ceil of inf) in their estimates before
    (:func:`fipy_granular.config.run.whole_steps`, one rule with the discharge's)."""
    with pytest.raises(ConfigError, match=rf"^{key.replace('.', '[.]')} = 1e-320: the run "
                                          r"would take inf time steps, more than the limit "
                                          r"of 2e\+09; raise it$"):
        resolve(raw)


def test_a_denormal_time_is_refused_and_1e_300_runs(tmp_path):
    """``until = 5e-324`` divided by zero (frame_times, then the compiled loop), and so did
    ``run.duration = 5e-324``: both refused now; 1e-300 runs."""
    silo = fg.Silo(fg.presets.stratification(), 20.0, nx=20)
    with pytest.raises(ParameterError, match=r"^until = 5e-324: the time from t = 0 must lie "
                                             r"in \[1e-300, 1e\+10\]"):
        silo.run(until=5e-324)
    with pytest.raises(ConfigError, match=r"^run\.duration = 5e-324: must lie in \[1e-300, "):
        resolve({"run": {"duration": 5e-324}})
    silo.run(until=1e-300)
    assert silo.t == 1e-300 and silo.steps >= 1


def test_a_name_too_long_is_one_line_for_run_job_and_sweep(tmp_path):
    """A bare OSError (ENAMETOOLONG) with the whole name before."""
    long = tmp_path / ("x" * 300)
    for call in (lambda: fg.run_job({}, output=long),
                 lambda: fg.sweep({"axes": {"mixture.lam": [4.0]}}, output=long)):
        with pytest.raises(fg.OutputError, match=r"file name too long \(ENAMETOOLONG\); "
                                                 r"nothing was written$"):
            call()
    assert list(tmp_path.iterdir()) == []


def test_the_cylinders_memory_refusal_names_the_configs_key_on_a_tie(monkeypatch):
    """nr = nz: the API named nz, the config cylinder.nr (one rule now: columns_lead)."""
    import fipy_granular.config.base as cfgbase
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 10000)
    mix = fg.presets.stratification()
    with pytest.raises(ParameterError, match=r"^nr = 200: 200 x 200 deposit cells"):
        fg.CylindricalSilo(mix, 100.0, nr=200, nz=200, height=300.0)
    with pytest.raises(ConfigError, match=r"^cylinder\.nr = 200: 200 x 200 deposit cells"):
        resolve({"cylinder": {"radius": 100.0, "nr": 200, "nz": 200, "height": 300.0}})


def test_a_stacked_renewal_keeps_rows_of_d_over_2_in_the_api(monkeypatch):
    import fipy_granular.numerics.state as state
    monkeypatch.setattr(state, "ROW_BUDGET", 50_000)
    mix = fg.presets.stratification()
    mixed = fg.Silo(mix, 100.0)
    stacked = fg.Silo(mix, 100.0, surface_renewal="stacked")
    assert mixed.ny == 250 and stacked.ny == math.ceil(2 * stacked.height) == 414


def test_a_signal_while_connecting_to_a_scheduler_is_a_stop(tmp_path, monkeypatch, capsys):
    """A Ctrl-C during the connection gave 'cannot connect' and exit 2 (after its timeout),
    or, once connected, 'finished cases are kept in OUT' for an OUT never made."""
    import os
    import signal
    import dask.distributed

    class Refusing:
        def __init__(self, *a, **kw):
            os.kill(os.getpid(), signal.SIGINT)   # the user's Ctrl-C, during the attempt
            raise OSError("Timed out trying to connect")
    monkeypatch.setattr(dask.distributed, "Client", Refusing)
    path = tmp_path / "s.toml"
    path.write_text('[axes]\n"mixture.lam" = [4.0]\n')
    assert main(["sweep", str(path), "-o", str(tmp_path / "o"), "--scheduler",
                 "tcp://127.0.0.1:1"]) == 130
    assert capsys.readouterr().err == ("interrupted before the sweep started; nothing was "
                                       "written\n")
    assert not (tmp_path / "o").exists()


def test_a_signal_after_the_last_case_is_still_a_stop(tmp_path, monkeypatch, capsys):
    """A SIGTERM while the summary is written was dropped (exit 0): the flag is looked at
    once the sweep's driver is done."""
    import os
    import signal
    import fipy_granular.run.sweep as sw
    real = sw._summary

    def summary(*a, **kw):
        os.kill(os.getpid(), signal.SIGTERM)
        return real(*a, **kw)
    monkeypatch.setattr(sw, "_summary", summary)
    path = tmp_path / "s.toml"
    path.write_text('[base]\nsilo = { length = 10.0, nx = 20 }\nrun = { rise = 1.0, frames = 1, '
                    'pictures = false, vtk = false }\n[axes]\n"mixture.lam" = [4.0]\n')
    assert main(["sweep", str(path), "-o", str(tmp_path / "o"), "--workers", "1",
                 "--quiet"]) == 130
    assert "finished cases are kept in" in capsys.readouterr().err
    assert (tmp_path / "o" / "summary.csv").is_file()


def test_fill_duration_has_the_configs_cell_range():
    """``nx = 1e9`` filled the memory (24 GB, the OOM killer) in the re-probe."""
    mix = fg.presets.stratification()
    with pytest.raises(ParameterError, match=r"^nx = 1000000000: must lie in \[3, "):
        fg.fill_duration(mix, 40.0, 6.0, (0.4, 0.4), nx=1e9)
    assert fg.fill_duration(mix, 40.0, 6.0, (0.4, 0.4), nx=1000) == fg.fill_duration(
        mix, 40.0, 6.0, (0.4, 0.4))


@pytest.mark.parametrize("output", [0, True, b"x", "", 3.5])
def test_run_output_must_be_a_path(output):
    """``output=0`` was a TypeError; ``output=""`` the current directory."""
    silo = fg.Silo(fg.presets.stratification(), 20.0, nx=20)
    with pytest.raises(ParameterError, match=r"^output = .*: must be a directory's path"):
        silo.run(until=1.0, output=output)
    assert silo.steps == 0


def test_finished_work_is_reported_with_signals_ignored_and_they_are_put_back():
    """A SIGINT or SIGTERM while a finished sweep (or run) is reported, or while Dask closes
    at exit, killed the process (-2, -15) or printed a traceback in the re-probe."""
    import signal
    from fipy_granular.run.signals import signals_ignored
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with signals_ignored():
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
        import os
        os.kill(os.getpid(), signal.SIGTERM)          # ignored: the test goes on
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize("argv,line", [
    (["info", ""], "error: directory = '': empty; give a directory"),
    (["redraw", ""], "error: directory = '': empty; give a directory"),
    (["init", "nodir/x.toml"], "error: file = 'nodir/x.toml': the directory '{tmp}/nodir' does "
                               "not exist"),
    (["steady", "--plot", "nodir/p.png"], "error: --plot = 'nodir/p.png': the directory "
                                          "'{tmp}/nodir' does not exist")])
def test_empty_directories_and_missing_parents_are_one_line(argv, line, tmp_path, monkeypatch,
                                                            capsys):
    """``info ""`` read "." and ``init nodir/x.toml`` said 'the previous file is kept' (exit
    1) in the re-probe."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert capsys.readouterr().err == line.format(tmp=tmp_path) + "\n"
    assert list(tmp_path.iterdir()) == []
