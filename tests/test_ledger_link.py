"""A ledger that is a hard link to a file elsewhere is never written through (issue 18's probe).

The ledger (``io/ledger.py``) is appended to as outputs are written.  A
ledger replaced by a hard link to a user's file outside the directory would
have its appends land in that file; opening a run for ``--resume`` replaces
such a ledger by a file of its own first, and an append that finds a link
made later refuses in one line.
"""

import os

import pytest

from fipy_granular.errors import OutputError
from fipy_granular.io.atomic import atomic_write_text
from fipy_granular.io.names import LEDGER
from fipy_granular.io.outdir import OutputDirectory


def _linked_run(tmp_path):
    out = tmp_path / "out"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x = 1\n")
    outside = tmp_path / "users_file.txt"
    outside.write_bytes((out / LEDGER).read_bytes())
    os.unlink(out / LEDGER)
    os.link(outside, out / LEDGER)
    return out, outside


def test_resume_replaces_a_hard_linked_ledger(tmp_path):
    out, outside = _linked_run(tmp_path)
    before = outside.read_bytes()
    with OutputDirectory(out, "resume"):
        atomic_write_text(out / "metrics.json", "{}\n")
    assert outside.read_bytes() == before  # the user's file: not a byte changed
    assert os.stat(outside).st_nlink == 1 and os.stat(out / LEDGER).st_nlink == 1
    assert (out / LEDGER).read_text().split() == ["config.toml", "metrics.json"]


def test_a_link_made_during_a_run_is_refused_not_written_through(tmp_path):
    out = tmp_path / "out"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x = 1\n")
        outside = tmp_path / "users_file.txt"
        os.link(out / LEDGER, outside)
        before = outside.read_bytes()
        with pytest.raises(OutputError, match="hard link"):
            atomic_write_text(out / "metrics.json", "{}\n")
        assert outside.read_bytes() == before
        assert not (out / "metrics.json").exists()


def test_a_run_killed_before_its_first_checkpoint_resumes_from_its_config(tmp_path, capsys):
    """kill -9 just after ``config.toml`` (a stranger's probe: ``--resume`` said only 'nothing
    to resume'; then it said to start again with ``--overwrite``, which without the config
    ran the built-in default over it): ``--resume`` starts the run from its config.toml,
    and the result is that of the config run anew."""
    from fipy_granular.cli import main
    from fipy_granular.config.api import resolve, to_toml
    out = tmp_path / "out"
    cfg = resolve({"silo": {"length": 20.0, "nx": 40},
                   "run": {"rise": 2.0, "frames": 1, "vtk": False, "pictures": False}})
    with OutputDirectory(out, "new"):  # what the run had written when it was killed
        atomic_write_text(out / "config.toml", to_toml(cfg))
    assert main(["run", "--resume", str(out), "--quiet"]) == 0, capsys.readouterr().err
    fresh = tmp_path / "fresh"
    assert main(["run", str(out / "config.toml"), "-o", str(fresh), "--quiet"]) == 0
    import json
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (out, fresh))
    for key in ("steps", "mass_balance", "config_hash"):
        assert a[key] == b[key], key


def test_a_kill_while_the_marker_is_written_leaves_a_directory_a_new_run_takes(tmp_path,
                                                                               capsys):
    """kill -9 between the lock and the marker leaves the lock and the marker's temporary file
    (a sweep's re-run found such a case 'not a fipy-granular output directory' and failed it,
    CI, 2026-12-17): the directory counts as empty, the temporary is removed, the run runs."""
    from fipy_granular.cli import main
    from fipy_granular.io.names import LOCK_NAME, MARKER
    from fipy_granular.io.outdir import directory_state
    out = tmp_path / "case"
    out.mkdir()
    (out / LOCK_NAME).write_bytes(b"")
    (out / f".{MARKER}.2xh8umk4.tmp").write_bytes(b'{"written_by": "fipy_gr')
    assert directory_state(out) == "empty"
    cfg = tmp_path / "c.toml"
    cfg.write_text('[silo]\nlength = 20.0\nnx = 40\n[run]\nrise = 2.0\nframes = 1\n'
                   'vtk = false\npictures = false\n')
    assert main(["run", str(cfg), "-o", str(out), "--quiet"]) == 0, capsys.readouterr().err
    assert not list(out.glob("*.tmp")) and (out / "metrics.json").is_file()
    mine = tmp_path / "mine"  # a user's file of that shape among others: not ours, kept
    mine.mkdir()
    (mine / f".{MARKER}.2xh8umk4.tmp").write_bytes(b"x")
    (mine / "notes.txt").write_text("mine")
    assert directory_state(mine) == "foreign"


def test_a_ctrl_c_inside_a_destructor_is_one_line_and_130(monkeypatch, capsys):
    """SIGINT while numba loads can land in llvmlite's ``ObjectRef.__del__``: Python prints it
    as 'Exception ignored ... Traceback' and goes on (CI, 2026-12-17). The command line
    raises it again where it catches it: exit 130, the one line 'interrupted'."""
    import sys
    import time
    from fipy_granular import cli

    class _Ref:
        def __del__(self):
            raise KeyboardInterrupt

    def presets(args):
        _Ref()  # dropped at once: its destructor raises
        time.sleep(0.5)  # the signal is handled here
        return 0
    monkeypatch.setattr(cli, "_cmd_presets", presets)
    hook = sys.unraisablehook
    assert cli.main(["presets"]) == 130
    err = capsys.readouterr().err
    assert err == "interrupted\n", err
    assert sys.unraisablehook is hook  # put back for whoever calls next
