"""A stranger's probe (fifth): files the command line writes over (``init``, ``steady
--plot``), an empty ``--output``, ``info`` of a missing path, the checks of
``fg.fill_duration`` and ``fg.fill_duration_cylindrical``, a TOML date in a message."""

import math
import os
import stat

import pytest

import fipy_granular as fg
from fipy_granular.cli import main
from fipy_granular.errors import ParameterError


def _special(path, kind):
    """A FIFO or a character device (the /dev/null node, 1:3) at ``path``."""
    if kind == "fifo":
        os.mkfifo(path)
    else:
        try:
            os.mknod(path, stat.S_IFCHR | 0o644, os.makedev(1, 3))
        except PermissionError:
            pytest.skip("mknod needs root")


def _listing(directory):
    return sorted((p.name, stat.S_IFMT(os.lstat(p).st_mode), os.lstat(p).st_size)
                  for p in directory.iterdir())


def _refused(argv, capsys, tmp_path, words):
    """``main(argv)`` exits 2 with one line holding ``words``, no traceback, nothing
    written in ``tmp_path``."""
    before = _listing(tmp_path)
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    for word in words:
        assert word in err, (word, err)
    assert _listing(tmp_path) == before
    return err


# ---------------------------------------------------------------- 1. init over a special file

@pytest.mark.parametrize("kind", ["fifo", "chardev"])
@pytest.mark.parametrize("overwrite", [False, True])
def test_init_refuses_a_device_or_fifo_with_or_without_overwrite(tmp_path, monkeypatch, capsys,
                                                                 kind, overwrite):
    """``init fakenull --overwrite`` replaced a device node (as root: /dev/null) with a file."""
    monkeypatch.chdir(tmp_path)
    _special(tmp_path / "fakenull", kind)
    err = _refused(["init", "fakenull"] + ["--overwrite"] * overwrite, capsys, tmp_path,
                   ["file = 'fakenull'", "not a regular file (a device, pipe or socket)"])
    assert "exists; give --overwrite" not in err
    mode = os.lstat(tmp_path / "fakenull").st_mode
    assert (stat.S_ISFIFO if kind == "fifo" else stat.S_ISCHR)(mode)


def test_init_refuses_a_directory_and_a_link_to_a_device(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    _refused(["init", "adir", "--overwrite"], capsys, tmp_path, ["file = 'adir'", "directory"])
    os.mkfifo(tmp_path / "fifo")
    os.symlink("fifo", tmp_path / "link")
    _refused(["init", "link", "--overwrite"], capsys, tmp_path,
             ["file = 'link'", "not a regular file"])


def test_init_over_a_link_to_a_regular_file(tmp_path, monkeypatch, capsys):
    """A link to a regular file: refused without --overwrite; with it, the atomic writer
    replaces the link itself by the new config (rename over the link), and the file the
    link pointed to is left as it was - the command never writes through a link."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("my notes\n")
    os.symlink("mine.txt", tmp_path / "cfg.toml")
    _refused(["init", "cfg.toml"], capsys, tmp_path, ["file = 'cfg.toml'", "exists"])
    assert main(["init", "cfg.toml", "--overwrite"]) == 0
    assert not os.path.islink(tmp_path / "cfg.toml")
    assert stat.S_ISREG(os.lstat(tmp_path / "cfg.toml").st_mode)
    assert "[silo]" in (tmp_path / "cfg.toml").read_text()
    assert (tmp_path / "mine.txt").read_text() == "my notes\n"


def test_init_still_writes_and_replaces_a_regular_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "a.toml"]) == 0
    (tmp_path / "a.toml").write_text("old\n")
    _refused(["init", "a.toml"], capsys, tmp_path, ["file = 'a.toml'", "exists",
                                                     "--overwrite"])
    assert main(["init", "a.toml", "--overwrite"]) == 0
    assert "[silo]" in (tmp_path / "a.toml").read_text()


# ---------------------------------------------------------------- 2. steady --plot

def test_steady_plot_refuses_an_existing_file_without_overwrite(tmp_path, monkeypatch, capsys):
    """``steady --plot thesis.png`` replaced the user's file silently."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "thesis.png").write_text("x\n")
    _refused(["steady", "--preset", "case-c", "--plot", "thesis.png"], capsys, tmp_path,
             ["--plot = 'thesis.png'", "exists", "--overwrite"])
    assert (tmp_path / "thesis.png").read_text() == "x\n"
    capsys.readouterr()
    assert main(["steady", "--preset", "case-c", "--plot", "thesis.png", "--overwrite"]) == 0
    assert "wrote thesis.png" in capsys.readouterr().out
    assert (tmp_path / "thesis.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("kind", ["fifo", "chardev"])
def test_steady_plot_refuses_a_device_or_fifo_even_with_overwrite(tmp_path, monkeypatch, capsys,
                                                                  kind):
    """A device node got 'wrote fake.png', a FIFO 'error: : File or stream is not seekable.'"""
    monkeypatch.chdir(tmp_path)
    _special(tmp_path / "fake.png", kind)
    for extra in ([], ["--overwrite"]):
        err = _refused(["steady", "--preset", "case-c", "--plot", "fake.png"] + extra, capsys,
                       tmp_path, ["--plot = 'fake.png'", "not a regular file"])
        assert "wrote" not in err


def test_steady_plot_writes_a_new_file_in_its_suffix_s_format(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["steady", "--preset", "case-c", "--plot", "new.pdf", "--points", "50"]) == 0
    assert (tmp_path / "new.pdf").read_bytes()[:5] == b"%PDF-"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.pdf"]  # no temporary left


# ---------------------------------------------------------------- 3. an empty --output

@pytest.mark.parametrize("argv", [["run", "-o", ""], ["run", "--output="],
                                  ["run", "--resume", ""],
                                  ["sweep", "missing.toml", "-o", ""],
                                  ["discharge", "missing-run", "-o", ""]])
def test_an_empty_output_is_refused(tmp_path, monkeypatch, capsys, argv):
    """``run -o ""`` wrote into silo-output."""
    monkeypatch.chdir(tmp_path)
    name = "--resume" if "--resume" in argv else "--output"
    _refused(argv, capsys, tmp_path, [f"{name} = ''", "empty"])
    assert not (tmp_path / "silo-output").exists()


# ---------------------------------------------------------------- 4. info of a missing path

def test_info_of_a_missing_path_says_it_does_not_exist(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    err = _refused(["info", str(tmp_path / "nonexist")], capsys, tmp_path, ["does not exist"])
    assert "config.toml" not in err
    os.symlink("nowhere", tmp_path / "dangling")
    _refused(["info", "dangling"], capsys, tmp_path, ["directory = 'dangling'",
                                                      "does not exist"])
    (tmp_path / "file.txt").write_text("x")
    _refused(["info", "file.txt"], capsys, tmp_path, ["directory = 'file.txt'",
                                                      "not a directory"])
    (tmp_path / "empty").mkdir()
    _refused(["info", "empty"], capsys, tmp_path, ["no config.toml"])


# ---------------------------------------------------------------- 5. fill_duration's checks

INF = math.inf


@pytest.mark.parametrize("length, rise, feed, words", [
    (100.0, -50.0, (0.5, 0.5), ["rise = -50.0", "(0, 1e+06]"]),
    (100.0, 0.0, (0.5, 0.5), ["rise = 0.0"]),
    (100.0, 2e6, (0.5, 0.5), ["rise = 2000000.0", "(0, 1e+06]"]),
    (100.0, INF, (0.5, 0.5), ["rise = inf", "finite"]),
    (0.5, 50.0, (0.5, 0.5), ["length = 0.5", "[1, 1e+06]"]),
    (1e300, 50.0, (0.5, 0.5), ["length = 1e+300", "[1, 1e+06]"]),
    (100.0, 50.0, (-1, 2), ["feed J1 = -1", ">= 0"]),
    (100.0, 50.0, (True, 1), ["feed J1 = True", "number"]),
    (100.0, 50.0, (INF, 1), ["feed J1 = inf", "finite"]),
    (100.0, 50.0, ("a", 1), ["feed J1 = 'a'", "number"]),
    (100.0, 50.0, (2e3, 1), ["feed J1 = 2000.0"]),
    (100.0, 50.0, (1e-9, 0.0), ["feed = (1e-09, 0.0)", ">= 1e-06"]),
    (100.0, 50.0, (1.0,), ["feed = (1.0,)", "pair"]),
])
def test_fill_duration_checks_what_the_silo_and_the_configs_check(length, rise, feed, words):
    """``fg.fill_duration(mix, 100.0, -50.0, (0.5, 0.5))`` returned -951; a feed (inf, 1) 0.0;
    a length 1e300 inf; ('a', 1) a raw ValueError."""
    mix = fg.presets.case_b()
    _one_refusal(lambda: fg.fill_duration(mix, length, rise, feed), words,
                 lambda: fg.Silo(mix, length, nx=10, ny=10, height=10.0, feed=feed))


def _one_refusal(call, words, constructor):
    """``call()`` refused in one line holding ``words``; the same line from ``constructor()``
    unless the refusal is of the rise (which a constructor does not take)."""
    with pytest.raises(ParameterError) as info:
        call()
    text = str(info.value)
    assert "\n" not in text
    for word in words:
        assert word in text, (word, text)
    if not words[0].startswith("rise"):  # the same verdict as the constructor's
        with pytest.raises(ParameterError) as built:
            constructor()
        assert str(built.value) == text


def test_fill_duration_ranges_are_in_grain_sizes_of_the_mixture():
    """The bounds scale with d (1 d <= L, rise <= 1e6 d), as the configs' do."""
    import dataclasses
    big = dataclasses.replace(fg.presets.case_b(), v=2.0)  # d = v / gamma = 2
    assert big.grain_size == 2.0
    with pytest.raises(ParameterError, match=r"length = 1.5: must lie in \[2, 2e\+06\]"):
        fg.fill_duration(big, 1.5, 10.0, (1.0, 1.0))
    with pytest.raises(ParameterError, match=r"rise = 2000002.0: must lie in \(0, 2e\+06\]"):
        fg.fill_duration(big, 100.0, 2.0e6 + 2.0, (1.0, 1.0))
    assert fg.fill_duration(big, 2.0e6, 2.0e6, (1.0, 1.0)) > 0  # both at their bounds


def test_fill_duration_of_valid_input_is_the_closed_form():
    """Valid calls are unchanged: an empty flat silo pours ``(tan(theta) L^2 / 2 + rise L) / J``
    (the docstring's form, theta the mean pure repose angle) - the quadrature of the heap's
    wedge is exact for a straight line on equal cells, to rounding (1e-12 relative); a
    schedule and a feed given as ints give the same."""
    for mix in (fg.presets.case_b(), fg.presets.stratification()):
        t11, t22, _, _ = mix.angles
        tan = math.tan(0.5 * (t11 + t22))
        for L, rise, feed in ((100.0, 50.0, (0.5, 0.5)), (37.3, 3.1, (0.2, 0.7)),
                              (1.0, 1e6, (1e-6, 0.0))):
            d = mix.grain_size
            L, rise = L * d, rise * d
            J = (feed[0] + feed[1]) * mix.v * d
            feed = (feed[0] * mix.v * d, feed[1] * mix.v * d)
            want = (tan * L * L / 2 + rise * L) / J
            assert fg.fill_duration(mix, L, rise, feed) == pytest.approx(want, rel=1e-12)
    mix = fg.presets.case_b()
    pair = fg.fill_duration(mix, 100.0, 50.0, (1, 2))
    assert pair == fg.fill_duration(mix, 100.0, 50.0, (1.0, 2.0))
    from fipy_granular.physics.feed import Constant
    assert fg.fill_duration(mix, 100.0, 50.0, Constant(1.0, 2.0)) == pytest.approx(pair,
                                                                                  rel=1e-12)


def test_fill_duration_rejects_a_non_mixture_and_no_cells():
    with pytest.raises(ParameterError, match="mixture = 'mix'"):
        fg.fill_duration("mix", 100.0, 50.0, (0.5, 0.5))
    with pytest.raises(ParameterError, match="nx = 0"):
        fg.fill_duration(fg.presets.case_b(), 100.0, 50.0, (0.5, 0.5), nx=0)


@pytest.mark.parametrize("radius, rise, feed, spout, words", [
    (60.0, -1.0, (3.0, 4.0), None, ["rise = -1.0", "(0, 1e+06]"]),
    (60.0, 2e6, (3.0, 4.0), None, ["rise = 2000000.0"]),
    (0.5, 20.0, (3.0, 4.0), None, ["radius = 0.5", "[1, 1e+06]"]),
    (1e300, 20.0, (3.0, 4.0), None, ["radius = 1e+300"]),
    (60.0, 20.0, (-1.0, 4.0), None, ["feed Q1 = -1.0"]),
    (60.0, 20.0, (True, 4.0), None, ["feed Q1 = True", "number"]),
    (60.0, 20.0, (INF, 4.0), None, ["feed Q1 = inf", "finite"]),
    (60.0, 20.0, ("a", 4.0), None, ["feed Q1 = 'a'", "number"]),
    (60.0, 20.0, (0.0, 0.0), None, ["feed = (0.0, 0.0)", ">= 1e-06"]),
    (60.0, 20.0, 5.0, None, ["feed = 5.0", "pair"]),
    (60.0, 20.0, (3.0, 4.0), 0.0, ["spout_radius = 0.0", "> 0"]),
    (60.0, 20.0, (3.0, 4.0), 60.0, ["spout_radius = 60.0", "smaller than radius"]),
    (60.0, 20.0, (3.0, 4.0), INF, ["spout_radius = inf", "finite"]),
])
def test_fill_duration_cylindrical_checks_what_the_cylinder_checks(radius, rise, feed, spout,
                                                                   words):
    mix = fg.presets.case_b()
    _one_refusal(lambda: fg.fill_duration_cylindrical(mix, radius, rise, feed,
                                                      spout_radius=spout), words,
                 lambda: fg.CylindricalSilo(mix, radius, nr=10, nz=10, height=10.0, feed=feed,
                                            spout_radius=spout))


def test_fill_duration_cylindrical_of_valid_input_is_its_closed_form():
    """The docstring's cone plus annulus over Q1 + Q2, as before (exactly: the same
    arithmetic)."""
    mix = fg.presets.stratification()
    t11, t22, _, _ = mix.angles
    for rw, rise, feed, rs in ((60.0, 20.0, (3.0, 4.0), None), (60.0, 20.0, (3, 4), 5.0)):
        r = 2.0 * mix.grain_size if rs is None else rs
        cone = 2 * math.pi * math.tan(0.5 * (t11 + t22)) * (rw**3 / 6 - rw * r**2 / 2
                                                            + r**3 / 3)
        want = (cone + rise * math.pi * (rw - r) * (rw + r)) / (feed[0] + feed[1])
        assert fg.fill_duration_cylindrical(mix, rw, rise, feed, spout_radius=rs) == want


# ---------------------------------------------------------------- 6. a TOML date in a message

@pytest.mark.parametrize("value, shown", [
    ("1979-05-27", "1979-05-27"),
    ("1979-05-27T07:32:00", "1979-05-27T07:32:00"),
    ("07:32:00", "07:32:00"),
    ("[1979-05-27, true]", "[1979-05-27, true]"),
])
def test_a_toml_date_is_shown_in_toml_s_spelling(tmp_path, monkeypatch, capsys, value, shown):
    """``length = 1979-05-27`` was echoed as ``datetime.date(1979, 5, 27)``."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.toml").write_text(f"[silo]\nlength = {value}\n")
    err = _refused(["run", "d.toml", "--dry-run"], capsys, tmp_path,
                   [f"silo.length = {shown}:"])
    assert "datetime" not in err
    from fipy_granular.config.base import shown as show
    import datetime
    assert show(datetime.date(1979, 5, 27)) == "1979-05-27"
    assert show([True, 1]) == "[true, 1]" and show(1.5) == "1.5" and show("a") == "'a'"
