"""Keys of the stepping a config does not use get a note (issue 18, leftovers): ``run.cfl``
under ``run.stepping = "fast"``, ``run.fast_cfl`` under ``"reference"`` were accepted
without a word.  The tests first show that they are unused (the same bits with them
changed, in every geometry and with the thick law), then that the note says so, in a
dry run, and only where a value differs from its default."""

import subprocess
import sys

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.config.api import resolve
from fipy_granular.config.run import stepping_notes
from fipy_granular.geometries import geometry_of

MIX = fg.presets.get("case-b")
D = MIX.grain_size


def _silo(**kw):
    return fg.Silo(MIX, 30 * D, nx=30, **kw)


def _cylinder(**kw):
    return fg.CylindricalSilo(MIX, 15 * D, nr=15, **kw)


def _drum(**kw):
    return fg.Drum(MIX, 12 * D, **kw)


UNUSED = {"fast": dict(cfl=0.07, gamma_dt=0.03), "reference": dict(fast_cfl=0.3, fast_uphill=0.2)}


@pytest.mark.parametrize("stepping", sorted(UNUSED))
@pytest.mark.parametrize("build,law", [(_silo, None), (_silo, "thick"), (_cylinder, None),
                                       (_drum, None)], ids=["silo", "silo-thick", "cylinder",
                                                             "drum"])
def test_the_other_steppings_keys_change_nothing(build, law, stepping):
    extra = {} if law is None else dict(law=law)
    a = build(stepping=stepping, **extra)
    b = build(stepping=stepping, **UNUSED[stepping], **extra)
    until = 3.0 / MIX.gamma
    a.run(until=until)
    b.run(until=until)
    assert a.steps == b.steps > 10
    sa, sb = a.state(), b.state()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)


def _cfg(geometry, run):
    base = {"silo": {"silo": {"length": 40.0}}, "cylinder": {"cylinder": {"radius": 20.0}},
            "drum": {"drum": {"radius": 20.0}}}[geometry]
    return resolve({**base, "run": run})


@pytest.mark.parametrize("geometry", ["silo", "cylinder", "drum"])
def test_the_note_names_the_unused_keys_and_only_those(geometry):
    cfg = _cfg(geometry, {"stepping": "fast", "cfl": 0.1})
    notes = geometry_of(cfg).notes(cfg)
    assert any(n.startswith("run.cfl = 0.1: not used by run.stepping = 'fast', whose step is "
                            "set by run.fast_cfl and run.fast_uphill") for n in notes), notes
    cfg = _cfg(geometry, {"stepping": "reference", "fast_cfl": 0.5, "cfl": 0.1})
    notes = [n for n in geometry_of(cfg).notes(cfg) if "not used" in n]
    assert notes == ["run.fast_cfl = 0.5: not used by run.stepping = 'reference', whose step "
                     "is set by run.cfl and run.gamma_dt"]
    # the defaults (given or not) and the stepping's own keys: no note
    for run in ({}, {"stepping": "fast", "fast_cfl": 0.5, "cfl": 0.2},
                {"stepping": "reference", "cfl": 0.1, "fast_uphill": geometry_of(cfg)
                 .stepping_defaults["fast_uphill"] if geometry == "drum" else 0.8}):
        cfg = _cfg(geometry, run)
        assert stepping_notes(cfg, geometry_of(cfg).stepping_defaults) == [], run


def test_a_dry_run_prints_the_note(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[silo]\nlength = 40.0\n[run]\nrise = 2.0\ncfl = 0.1\n')
    res = subprocess.run([sys.executable, "-m", "fipy_granular", "run", str(path), "--dry-run"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert ("note: run.cfl = 0.1: not used by run.stepping = 'fast'"
            in res.stdout + res.stderr)
