"""Parameter sweeps on a local Dask cluster."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fipy_granular.errors import ConfigError
from fipy_granular.run.sweep import expand_cases, load_sweep, run_case, summary_columns, sweep

SMALL = {
    "mode": "product",
    "base": {"mixture": {"preset": "stratification"}, "silo": {"length": 30.0, "nx": 60},
             "run": {"rise": 6.0, "frames": 4}},
    "axes": {"mixture.lam": [4.0, 12.0], "feed.J1": [0.25, 0.5]},
}


def test_sweep_on_a_local_cluster_equals_cases_run_one_by_one(tmp_path):
    import xarray as xr
    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        ds = sweep(SMALL, output=tmp_path / "sw", client=client, progress=False)
    assert dict(ds.sizes) == {"mixture.lam": 2, "feed.J1": 2}
    assert set(ds["status"].values.ravel()) == {"done"}
    on_disk = xr.open_dataset(tmp_path / "sw" / "summary.nc", engine="scipy")
    np.testing.assert_array_equal(on_disk["steps"].values, ds["steps"].values)
    # each metric carries its unit, as metrics.json gives it (it had none)
    assert on_disk["layers.wavelength"].attrs["units"].startswith("d (grain sizes)")
    assert on_disk["steps"].attrs["units"].startswith("1 (count)")
    for values, raw in expand_cases(load_sweep(SMALL)):
        alone = run_case(raw, tmp_path / f"alone-{values['mixture.lam']}-{values['feed.J1']}")
        assert alone["status"] == "done"
        row = ds.sel({"mixture.lam": values["mixture.lam"], "feed.J1": values["feed.J1"]})
        for col in summary_columns():
            if col == "wall_time_s":
                continue
            want = alone["metrics"]
            for part in col.split("."):
                want = want.get(part) if isinstance(want, dict) else None  # None: other kinds
            got = row[col].item()
            if want is None:
                assert np.isnan(got)
            else:
                assert got == want, col


def test_a_bad_axis_value_fails_before_any_case_runs(tmp_path):
    spec = dict(SMALL, axes={"mixture.theta11": [32.0, 95.0]})
    with pytest.raises(ConfigError, match=r"sweep\.axes\.mixture\.theta11 = 95\.0"):
        sweep(spec, output=tmp_path / "sw", workers=1, progress=False)
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize("text,key", [
    ('mode = "cross"\n[axes]\n"mixture.lam" = [1.0]\n', "sweep.mode"),
    ('[axes]\n"mixture.lamda" = [1.0]\n', "sweep.axes.mixture.lamda"),
    ('mode = "zip"\n[axes]\n"mixture.lam" = [1.0, 2.0]\n"feed.J1" = [0.1]\n', "same length"),
    ('[base.silo]\nnx = -3\n[axes]\n"mixture.lam" = [1.0]\n', "silo.nx = -3"),
    ('workers = 3\n[axes]\n"mixture.lam" = [1.0]\n', "sweep.workers"),
])
def test_bad_sweep_files(tmp_path, text, key, capsys):
    """The command line in process (``python -m fipy_granular`` exits with main's status);
    the first file also in a subprocess, as a user's shell sees it."""
    from fipy_granular.cli import main
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_sweep(path)
    assert main(["sweep", str(path), "--output", str(tmp_path / "o")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    if text.startswith('mode = "cross"'):
        res = subprocess.run([sys.executable, "-m", "fipy_granular", "sweep", str(path),
                              "--output", str(tmp_path / "o")], capture_output=True, text=True)
        assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


#: six cases of about 0.5 s each here (1.6 s with pictures and frames; no check here reads
#: either: a sweep's pictures are drawn in test_sweep_on_a_local_cluster_equals_...)
SLOW = """
mode = "zip"
[base]
mixture = { preset = "stratification" }
silo = { length = 60.0, nx = 240 }
run = { rise = 10.0, frames = 4, pictures = false, vtk = false }
[axes]
"feed.J1" = [0.40, 0.42, 0.44, 0.46, 0.48, 0.50]
"""


def _finished(out):
    return sorted(p.parent.name for p in (out / "cases").glob("*/metrics.json"))


@pytest.mark.parametrize("how", ["kill", "ctrl-c"])
def test_interrupted_sweep_rerun_completes_only_the_missing_cases(tmp_path, how):
    path = tmp_path / "s.toml"
    path.write_text(SLOW)
    out = tmp_path / "sw"
    cmd = [sys.executable, "-m", "fipy_granular", "sweep", str(path), "--output", str(out),
           "--workers", "1", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 240
    while len(_finished(out)) < 2 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    if how == "kill":
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, no goodbye
        proc.wait()
    else:  # an impatient user: Ctrl-C, then a SIGTERM 20 ms later; either may land inside
        # distributed's own waits, which logged a NameError traceback from its event loop
        os.kill(proc.pid, signal.SIGINT)
        time.sleep(0.02)
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130 and "run the same command again" in err
        assert "Traceback" not in err
        assert "Restarting worker" not in err  # the killed worker is not restarted, nor logged
    before = _finished(out)
    assert 2 <= len(before) < 6
    stamps = {c: (out / "cases" / c / "metrics.json").stat().st_mtime_ns for c in before}
    res = subprocess.run(cmd[:-1], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    # every case is done; those finished before say so (they were listed "skipped")
    assert f"6 done ({len(before)} finished before, not run again), 0 failed" in res.stdout
    assert len(_finished(out)) == 6
    for c, stamp in stamps.items():  # finished cases were not run again
        assert (out / "cases" / c / "metrics.json").stat().st_mtime_ns == stamp


def test_cli_connects_to_an_existing_scheduler(tmp_path):
    """`--scheduler ADDRESS`: the cases run on a cluster started elsewhere."""
    from dask.distributed import LocalCluster
    path = tmp_path / "s.toml"
    path.write_text('[base]\nmixture = { preset = "case-b" }\nsilo = { length = 20.0, nx = 40 }\n'
                    'run = { rise = 4.0, frames = 2 }\n[axes]\n"feed.J1" = [0.3, 0.5]\n')
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        res = subprocess.run([sys.executable, "-m", "fipy_granular", "sweep", str(path),
                              "--output", str(tmp_path / "o"), "--scheduler",
                              cluster.scheduler_address, "--quiet"],
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        # the CLI did not close a cluster it does not own
        from dask.distributed import Client
        with Client(cluster.scheduler_address) as client:
            assert len(client.scheduler_info()["workers"]) == 1
    assert len(list((tmp_path / "o" / "cases").glob("*/metrics.json"))) == 2


def test_too_many_workers_are_refused_before_anything(tmp_path, capsys):
    """``--workers 100000`` hung the driver (5 GB after 10 min, deaf to signals)."""
    from fipy_granular.cli import main
    from fipy_granular.errors import ParameterError
    cap = 4 * (os.cpu_count() or 1)
    with pytest.raises(ParameterError, match=rf"^workers = 100000: at most {cap} \(4 per core"):
        sweep(SMALL, output=tmp_path / "sw", workers=100000, progress=False)
    path = tmp_path / "s.toml"
    path.write_text('[axes]\n"mixture.lam" = [4.0]\n')
    assert main(["sweep", str(path), "--output", str(tmp_path / "o"), "--workers",
                 str(cap + 1)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"workers = {cap + 1}: at most {cap}" in err
    assert not (tmp_path / "sw").exists() and not (tmp_path / "o").exists()


@pytest.mark.parametrize("address,why", [("not a url", "missing port number"),
                                         ("tcp://127.0.0.1:1", "Timed out")])
def test_a_scheduler_that_does_not_answer_is_one_line_and_writes_nothing(tmp_path, capsys,
                                                                         address, why):
    """A bad --scheduler gave a traceback (or 'error: : Timed out...') and left a sweep
    directory with a summary of cases 'not run'."""
    from fipy_granular.cli import main
    path = tmp_path / "s.toml"
    path.write_text('[axes]\n"mixture.lam" = [4.0]\n')
    assert main(["sweep", str(path), "--output", str(tmp_path / "o"), "--scheduler",
                 address]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: scheduler = '{address}': cannot "
                                                    "connect (") and why in err, err
    assert not (tmp_path / "o").exists()


def test_a_case_stopped_after_its_metrics_is_finished_not_counted_done(tmp_path):
    """A case killed between its metrics.json and its checkpoint's mark of completion (its
    pictures not drawn) was listed 'done, before' by the next run of the sweep and never
    finished; it is resumed now, and its pictures drawn."""
    from fipy_granular.io.checkpoint import load_checkpoint, save_checkpoint
    raw = {"mixture": {"preset": "stratification"}, "silo": {"length": 20.0, "nx": 40},
           "run": {"rise": 3.0, "frames": 2, "pictures": True, "vtk": False}}
    out = tmp_path / "case"
    first = run_case(raw, out)
    assert first["status"] == "done" and not first.get("before")
    state, meta = load_checkpoint(out / "checkpoint.npz")
    meta["complete"] = False                   # as left by a kill before the mark
    save_checkpoint(out / "checkpoint.npz", state, meta)
    (out / "deposit.png").unlink()
    again = run_case(raw, out)
    assert again["status"] == "done" and not again.get("before")
    assert (out / "deposit.png").is_file()
    assert again["metrics"]["steps"] == first["metrics"]["steps"]
    third = run_case(raw, out)                 # now complete: not run again
    assert third["status"] == "done" and third["before"] is True
