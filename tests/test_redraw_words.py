"""``fipy-granular redraw RUN`` refuses in its own words (issue 18, the last probe's
leftovers): the resume's words it borrowed named ``--overwrite`` and ``--output``, options
redraw does not have.  Each refusal is one line, exit 2, and writes nothing."""

import subprocess
import sys
import textwrap

import pytest

from fipy_granular import cli


@pytest.mark.parametrize("case,why", [
    ("missing", "does not exist"), ("file", "is a file, not a run's directory"),
    ("empty", "is empty: no run to redraw"),
    ("foreign", "not a fipy-granular output directory")])
def test_redraw_refusals_name_no_option_it_lacks(tmp_path, capsys, case, why):
    path = tmp_path / "run"
    if case == "file":
        path.write_text("mine")
    elif case in ("empty", "foreign"):
        path.mkdir()
        if case == "foreign":
            (path / "notes.txt").write_text("mine")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert cli.main(["redraw", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: redraw = '{path}': {why}\n"
    assert "--overwrite" not in err and "--output" not in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_redraw_of_a_run_in_use_says_wait(tmp_path, capsys):
    """A live process holds the run's lock: 'wait for it', without '--output'."""
    out = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import time
        from fipy_granular.io.outdir import OutputDirectory
        from pathlib import Path
        with OutputDirectory({str(out)!r}, "new", kind="run"):
            (Path({str(out)!r}) / "config.toml").write_text("")  # a run just begun
            print("held", flush=True)
            time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert cli.main(["redraw", str(out)]) == 2
        err = capsys.readouterr().err
        assert "is in use by another fipy-granular process" in err and "wait for it" in err
        assert "--output" not in err and err.count("\n") == 1
    finally:
        holder.kill()
        holder.wait()


def test_redraw_of_a_sweep_directory_says_what_it_holds(tmp_path, capsys):
    """A sweep's directory: 'holds a fipy-granular 'sweep', not a run' (it added 'choose
    another --output')."""
    from fipy_granular.io.outdir import OutputDirectory
    out = tmp_path / "sw"
    with OutputDirectory(out, "new", kind="sweep"):
        (out / "summary.csv").write_text("case\n")
    assert cli.main(["redraw", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: output '{out}': holds a fipy-granular 'sweep', not a run\n"
