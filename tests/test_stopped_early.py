"""A Ctrl-C outside the stepping says what OUT holds, in the same words for ``run`` and for a
geometry's own command (``discharge``): the wordings had drifted apart (issue 18, the last
probe: "holds the run's config.toml" against "holds its config.toml"; an empty OUT was
"nothing was written" for ``run``).  One function, :func:`fipy_granular.cli._stopped_early`;
the discharge's three cases are in ``tests/test_probe4.py``."""

import pytest

import fipy_granular.run.job as job
from fipy_granular.cli import main


@pytest.mark.parametrize("written,text", [
    ("checkpoint", "interrupted: continue with `fipy-granular run --resume {out}`"),
    ("config", "interrupted before the first checkpoint: {out} holds its config.toml only; "
               "`fipy-granular run --resume {out}` starts it from there"),
    ("empty", "interrupted before the run started; {out} is left empty"),
    ("nothing", "interrupted before the run started; nothing was written"),
])
def test_a_run_stopped_outside_its_stepping_says_what_it_left(tmp_path, monkeypatch, capsys,
                                                              written, text):
    out = tmp_path / "out"

    def stopped(cfg, output, **kw):
        if written != "nothing":
            out.mkdir()
        if written in ("config", "checkpoint"):
            (out / "config.toml").write_text("")
        if written == "checkpoint":
            (out / "checkpoint.npz").write_bytes(b"")
        raise KeyboardInterrupt
    monkeypatch.setattr(job, "run_job", stopped)
    assert main(["run", "-o", str(out), "--quiet"]) == 130
    assert capsys.readouterr().err == text.format(out=out) + "\n"
