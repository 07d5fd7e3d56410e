"""A stop asked for while a frame is written is honoured inside the frame (issue 18).

A large frame (the lab cell's XDMF deposit at the default grid: 7.3 M cells, about 1.8 s)
was written whole before a SIGINT or SIGTERM was looked at.  Now the controller looks
before each frame handler, and the XDMF writer between the parts of its file
(:meth:`fipy_granular.run.controller.Controller.check_stop`): the frame is left, not
counted, and a resumed run writes it again, so the resumed output is the uninterrupted
one.  Small fills only (60 x 24 cells).
"""

import os
import signal

import numpy as np
import pytest

from fipy_granular.run.controller import Controller, FrameInterrupted


class _Clock:
    """A model that steps by 1 to its targets (the controller's protocol)."""

    def __init__(self):
        self.t, self.steps = 0.0, 0

    def advance(self, t_end, max_steps):
        n = 0
        while self.t < t_end and n < max_steps:
            self.t = min(self.t + 1.0, t_end)
            self.steps += 1
            n += 1
        return n


def test_a_stop_inside_a_frame_leaves_it_uncounted_and_a_resume_writes_it_again():
    """The stop asked for inside the first part of frame 2 (which looks between its parts,
    as the XDMF deposit does): run() returns "stopped" with 2 frames done, the other parts
    never called; a controller resumed with those 2 frames calls every part of frame 2
    again, then frame 3."""
    model, calls = _Clock(), []
    ctl = Controller(model, [0.0, 2.0, 4.0, 6.0])

    def first(m, k):
        calls.append((k, "a"))
        if k == 2:
            ctl.request_stop("test")  # a signal while its arrays are built
        ctl.check_stop()  # nothing of the frame is on disk yet: it is left
    ctl.add_frame_handler(first)
    for name in "bc":
        ctl.add_frame_handler(lambda m, k, name=name: calls.append((k, name)))
    assert ctl.run() == "stopped"
    assert ctl.frames_done == 2 and model.t == 4.0
    assert calls[-2:] == [(1, "c"), (2, "a")]
    again = Controller(model, [0.0, 2.0, 4.0, 6.0], frames_done=2)
    for name in "abc":
        again.add_frame_handler(lambda m, k, name=name: calls.append((k, name)))
    assert again.run() == "done"
    assert calls[-6:] == [(2, "a"), (2, "b"), (2, "c"), (3, "a"), (3, "b"), (3, "c")]
    assert model.steps == 6  # no step taken twice


def test_a_frame_one_handler_has_written_is_finished_before_the_stop():
    """A stop asked for once the first handler of frame 1 has written: the later handlers
    still write frame 1 (their own checks do not leave it), then run() stops with it
    counted - a stopped directory lists exactly the frames its checkpoint counts."""
    model, calls = _Clock(), []
    ctl = Controller(model, [0.0, 1.0, 2.0])
    ctl.add_frame_handler(lambda m, k: (calls.append((k, 0)),
                                        ctl.request_stop(15) if k == 1 else None))

    def second(m, k):
        ctl.check_stop()  # a no-op: frame 1 is begun on disk
        calls.append((k, 1))
    ctl.add_frame_handler(second)
    assert ctl.run() == "stopped" and ctl.frames_done == 2
    assert calls == [(0, 0), (0, 1), (1, 0), (1, 1)]
    ctl.check_stop()  # no frame open: nothing to leave


def test_a_stop_before_a_frame_leaves_all_of_it():
    """A stop asked for between chunks that lands as frame 1 is due: no handler of it runs."""
    model, calls = _Clock(), []
    ctl = Controller(model, [0.0, 1.0, 2.0])
    ctl.add_frame_handler(lambda m, k: calls.append(k))
    ctl.add_wall_handler(lambda m: ctl.request_stop(2) if m.t >= 1.0 else None, 0.0)
    assert ctl.run() == "stopped" and ctl.frames_done == 1 and calls == [0]
    with pytest.raises(FrameInterrupted):
        ctl._frame_open = True
        ctl.check_stop()


def _small(**run):
    from fipy_granular.config.api import resolve
    return resolve({"mixture": {"preset": "stratification"},
                    "silo": {"length": 30.0, "nx": 60},
                    "run": {"rise": 6.0, "frames": 4, "pictures": False, "output": "xdmf",
                            **run}})


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_an_xdmf_frame_abandons_it_and_the_resume_is_the_whole_run(
        tmp_path, monkeypatch, signum):
    """A signal while frame 2's deposit arrays are built: the run stops (Interrupted)
    without compressing them (no ``deposit_00002.h5``, the index and the checkpoint list
    frames 0 and 1); ``--resume`` writes the rest, and the series, index and checkpoint
    are those of the run that was not stopped (arrays bit for bit)."""
    from fipy_granular.geometries.silo import output
    from fipy_granular.io import xdmf
    from fipy_granular.io.checkpoint import load_checkpoint
    from fipy_granular.io.xdmf import read_series
    from fipy_granular.run.job import Interrupted, run_job
    cfg = _small()
    whole = tmp_path / "whole"
    run_job(cfg, output=whole, quiet=True)

    built, compressed = [], []
    original, original_h5 = output.deposit_arrays, xdmf._h5_bytes

    def arrays(*a, **k):
        built.append(1)
        if len(built) == 3:  # frame 2
            os.kill(os.getpid(), signum)
        return original(*a, **k)

    def h5(datasets, *a, **k):
        compressed.append(sorted(datasets))
        return original_h5(datasets, *a, **k)
    monkeypatch.setattr(output, "deposit_arrays", arrays)
    monkeypatch.setattr(xdmf, "_h5_bytes", h5)
    out = tmp_path / "out"
    with pytest.raises(Interrupted):
        run_job(cfg, output=out, quiet=True)
    assert len(built) == 3
    assert not (out / "deposit_00002.h5").exists()
    assert [t for t, _ in read_series(out / "deposit.xdmf")[2]] == \
        [t for t, _ in read_series(whole / "deposit.xdmf")[2]][:2]
    _, meta = load_checkpoint(out / "checkpoint.npz")
    assert len(meta["frames"]) == 2 and not meta["complete"]
    # frame 2's file was begun in memory and left before its first array was compressed
    assert sum(1 for names in compressed if "phi1" in names) == 3
    monkeypatch.setattr(output, "deposit_arrays", original)
    run_job(output=out, resume=True, quiet=True)

    a, b = read_series(whole / "deposit.xdmf"), read_series(out / "deposit.xdmf")
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert [t for t, _ in a[2]] == [t for t, _ in b[2]] and len(a[2]) == 5
    for (_, fa), (_, fb) in zip(a[2], b[2]):
        assert sorted(fa) == sorted(fb)
        for name in fa:
            assert np.array_equal(fa[name], fb[name], equal_nan=True), name
    assert (whole / "deposit.xdmf").read_bytes() == (out / "deposit.xdmf").read_bytes()
    sa, ma = load_checkpoint(whole / "checkpoint.npz")
    sb, mb = load_checkpoint(out / "checkpoint.npz")
    for key in sa:
        assert np.array_equal(sa[key], sb[key]), key
    assert ma["frames"] == mb["frames"] and mb["complete"]


def test_an_interrupted_command_exits_at_once_only_from_the_shell(monkeypatch, tmp_path):
    """``main()`` (a test, a script, with or without argv) returns 130 and never calls
    ``os._exit``; the command itself (``shell_main``) exits at once with 130 (the
    interpreter's teardown skipped), unless Dask is loaded, and returns other statuses."""
    import sys
    from fipy_granular import cli
    exits = []
    monkeypatch.setattr(cli.os, "_exit", lambda status: exits.append(status))
    monkeypatch.setattr(cli, "_main", lambda argv: 130)
    monkeypatch.setattr(sys, "argv", ["fipy-granular", "run"])
    assert cli.main(["run"]) == 130 and cli.main() == 130 and exits == []
    monkeypatch.delitem(sys.modules, "dask", raising=False)
    monkeypatch.delitem(sys.modules, "distributed", raising=False)
    cli.shell_main()
    assert exits == [130]
    monkeypatch.setitem(sys.modules, "dask", object())
    cli.shell_main()
    assert exits == [130]  # a sweep's Dask closes its clusters at exit: not skipped
    monkeypatch.setattr(cli, "_main", lambda argv: 0)
    assert cli.shell_main() == 0 and exits == [130]


def test_sigterm_while_the_job_starts_is_a_ctrl_c(tmp_path):
    """SIGTERM before the job's handlers are in place (the model being built, the kernels
    loading) is turned into the command line's interrupt: one line and 130, not the default
    kill (-15 with nothing said and a temporary left; a stranger's probe)."""
    import signal
    from fipy_granular import cli
    seen = []

    def main_(argv):
        try:
            signal.raise_signal(signal.SIGTERM)  # as a kill -TERM landing now
        except KeyboardInterrupt:
            seen.append("interrupt")
            return 130
        return 0
    original = cli._main
    try:
        cli._main = main_
        assert cli.main(["run"]) == 130 and seen == ["interrupt"]
    finally:
        cli._main = original
    assert signal.getsignal(signal.SIGTERM) is not cli._terminate  # put back
