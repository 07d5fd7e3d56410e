"""Findings of the last session's probes (issues 16 and 18), each reproduced here.

1. The Python API runs the configs' memory check (one definition,
   :func:`fipy_granular.config.base.check_memory`): a grid beyond memory is a
   one-line ParameterError naming the argument, not numpy's MemoryError (nor, in
   the drum, a loop that never ends).
2. ``--overwrite --resume`` is refused as contradictory (exit 2, one line).
3. ``info`` of a run without a wavelength says so, not "wavelength none d".
5. A step-limit refusal names ``flow.shear_rate`` when the thick law's shear rate is what
   makes the steps short.
6. ``flow.shear_rate`` with the thin law, which does not use it, is refused.
7. A fill whose surface falls far short of ``run.rise`` says so after the run (closing
   output, ``info``, metrics.json's ``notes``).
8. The dry run's step estimate of the thick law against the steps taken.
"""

import io
import json
import math
import re
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout

import pytest

import fipy_granular as fg
from fipy_granular import presets
from fipy_granular.cli import main
from fipy_granular.config import base as cfgbase
from fipy_granular.config.api import build, estimate, resolve, to_toml
from fipy_granular.errors import ConfigError, ParameterError
from fipy_granular.physics.flow import FlowLaw
from fipy_granular.run.job import run_job
from fipy_granular.run.report import summarise


def _cli(*args):
    """``main(args)`` in this process: (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        status = main(list(args))
    return status, out.getvalue(), err.getvalue()


# ------------------------------------------------------------------ 1. memory, the API's check
MEMORY = re.compile(r"need about ([\d.e+]+) GB of memory, this machine has ([\d.e+]+) GB "
                    r"available$")


@pytest.mark.parametrize("make, start", [
    (lambda: fg.Silo(presets.case_b(), 1e6, 10**7, 1e7, 10**7),
     "nx = 10000000: 10000000 x 10000000 deposit cells "),
    (lambda: fg.CylindricalSilo(presets.case_b(), 100.0, 10**7, 1e7, 10**6),
     "nr = 10000000: 10000000 x 1000000 deposit cells "),
])
def test_api_refuses_a_deposit_beyond_memory_as_the_config_does(make, start):
    """A grid of 1e13-1e14 cells (petabytes): numpy's raw MemoryError before; now the
    configs' one line, with the bytes the config's estimate gives for that grid."""
    with pytest.raises(ParameterError) as info:
        make()
    msg = str(info.value)
    assert msg.startswith(start) and MEMORY.search(msg), msg
    nx, ny = (int(n) for n in re.search(r"(\d+) x (\d+) deposit", msg).groups())
    # the bytes: 10 float64 arrays of the deposit, 40 of the surface, a checkpoint and a
    # frame (config.base.column_sizes), counted here by hand
    cells = nx * ny
    need = 10 * 8 * cells + 40 * 8 * nx + (3 * 8 * cells + 8 * 8 * nx + 4096) \
        + (7 * 8 * cells + 7 * 8 * nx + 4096)
    assert float(MEMORY.search(msg).group(1)) == pytest.approx(need / 1e9, rel=2e-3)


def test_silo_config_and_api_give_the_same_refusal(monkeypatch):
    # the machine's memory fixed: it moves between two reads on a shared machine (24.5 and
    # 24.7 GB were read 1 s apart, and the messages differed by it)
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 2e10)
    raw = {"silo": {"length": 1e6, "nx": 10**7, "height": 1e7, "ny": 10**7}}
    with pytest.raises(ConfigError) as config:
        resolve(raw)
    with pytest.raises(ParameterError) as api:
        fg.Silo(presets.get("case-b"), 1e6, 10**7, 1e7, 10**7)
    assert str(config.value) == "silo." + str(api.value)


def test_api_memory_check_reads_the_available_memory(monkeypatch):
    """The check compares with what is available: a grid that fits in 2 GB is built, one of
    6.4 GB is refused (the machine's memory replaced by 2 GB), naming the finer direction
    (4 rows per grain size against 2 columns), as the config's check does."""
    monkeypatch.setattr(cfgbase, "available_memory", lambda: 2e9)
    fg.Silo(presets.case_b(), 100.0, 200, 60.0, 120)  # a few MB
    with pytest.raises(ParameterError, match=r"^ny = 200000: 200 x 200000 deposit cells need "
                                             r"about 6\.4 GB of memory, this machine has 2 GB "
                                             r"available$"):
        fg.Silo(presets.case_b(), 100.0, 200, 50000.0, 200000)


def test_drum_api_refuses_a_bed_beyond_memory_within_seconds():
    """A drum of 1.6e12 bed cells looped in Python before allocating (it did not end in 60
    s); now the drum config's check, in a subprocess bounded to 60 s."""
    code = ("import fipy_granular as fg\n"
            "try:\n"
            "    fg.Drum(fg.presets.case_b(), 1e4, n=10**6, omega=1e-5)\n"
            "except fg.ParameterError as exc:\n"
            "    print(exc)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    msg = proc.stdout.strip()
    assert msg.startswith("n = 1000000: 500000 x 3141593 bed cells need about "), msg
    assert MEMORY.search(msg), msg
    with pytest.raises(ConfigError) as config:
        resolve({"drum": {"radius": 1e4, "n": 10**6, "omega": 1e-5}})
    # the config's grid of the same drum is within a few cells of the model's
    assert str(config.value).startswith("drum.n = 1000000: 500000 x 314159"), config.value


# ------------------------------------------------------------------ 2. --overwrite --resume
def test_overwrite_with_resume_is_refused(tmp_path):
    status, out, err = _cli("run", "--overwrite", "--resume", str(tmp_path / "run"))
    assert status == 2 and out == "", (status, out, err)
    assert err.count("\n") == 1 and "--overwrite and --resume" in err \
        and "contradictory" in err, err
    with pytest.raises(ParameterError, match="^overwrite = True and resume = True: "
                                             "contradictory"):
        run_job(None, output=tmp_path / "run", overwrite=True, resume=True)
    assert not (tmp_path / "run").exists()


# ------------------------------------------------------------------ 3. info without a wavelength
TINY = {"silo": {"length": 20.0, "nx": 40}, "feed": {"J1": 1.0, "J2": 0.0},
        "run": {"rise": 3.0, "frames": 2, "vtk": False, "pictures": False}}


def test_info_of_a_run_without_a_wavelength(tmp_path):
    """One species alone: no layers, a null wavelength; ``info`` says why there is none."""
    run_job(TINY, output=tmp_path / "run", quiet=True)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["layers"]["wavelength"] is None
    lines = summarise(tmp_path / "run")
    layer = [line for line in lines if "layers at" in line]
    assert len(layer) == 1 and "none d" not in layer[0], lines
    assert layer[0].endswith("no wavelength measured (it needs two layer pairs or more)"), layer


# ------------------------------------------------------------------ 5. flow.shear_rate named
THICK_LONG = {"silo": {"length": 1000.0, "nx": 10000},
              "flow": {"law": "thick", "shear_rate": 1000.0}}


def test_step_limit_names_the_shear_rate_that_makes_the_steps_short():
    """At 1000 gamma the thick layer's wave speed is sqrt(1000) = 31.6 times the default
    rate's (sqrt(2 s J)), so the steps are 31.6 times more: 2.03e9, over the 2e9 limit,
    where the default rate takes 6.4e7.  The refusal names flow.shear_rate (it named
    run.rise) and says by how much."""
    raw = {**THICK_LONG, "run": {"rise": 3000.0}}
    with pytest.raises(ConfigError) as info:
        resolve(raw)
    msg = str(info.value)
    assert msg.startswith("flow.shear_rate = 1000.0: the run would take about"), msg
    factor = float(re.search(r"takes about ([\d.]+) times the steps", msg).group(1))
    assert factor == pytest.approx(math.sqrt(1000.0), rel=2e-3)
    default = resolve({**raw, "flow": {"law": "thick"}})  # the default rate: accepted
    assert estimate(default)["steps"] < 2e9


def test_the_week_refusal_names_the_shear_rate(tmp_path):
    """1.4e9 steps of 10,000 cells, 8.3 days at the nominal cost: refused before anything
    is written, naming flow.shear_rate (a week's run at the default rate: 4.5e7 steps)."""
    with pytest.raises(ConfigError, match=r"^flow\.shear_rate = 1000\.0: the run would take "
                                          r"about 1\.4\d?e\+09 steps .* more than a week"):
        run_job({**THICK_LONG, "run": {"rise": 2000.0}}, output=tmp_path / "run", quiet=True)
    assert not (tmp_path / "run").exists()


def test_cylinder_and_drum_step_refusals_say_what_the_shear_rate_costs():
    for raw, lead in (({"cylinder": {"radius": 1000.0, "nr": 10000},
                        "flow": {"law": "thick", "shear_rate": 1000.0},
                        "run": {"rise": 300.0}}, "run.rise = 300.0: "),
                      ({"drum": {"radius": 50.0, "omega": 1e-4},
                        "flow": {"law": "thick", "shear_rate": 1000.0},
                        "run": {"rotations": 1e5}}, "run.rotations = 100000.0: ")):
        with pytest.raises(ConfigError) as info:
            resolve(raw)
        msg = str(info.value)
        assert msg.startswith(lead) and re.search(
            r"flow\.shear_rate = 1000 gamma takes about [\d.]+ times the steps of the "
            r"default 1 gamma", msg), msg


# ------------------------------------------------------------------ 6. shear_rate, thin law
@pytest.mark.parametrize("shear", [2.0, "50 1/s"])
def test_shear_rate_with_the_thin_law_is_refused(shear):
    raw = {"flow": {"law": "thin", "shear_rate": shear}}
    if isinstance(shear, str):
        raw["units"] = {"grain_size": "0.8 mm"}
    with pytest.raises(ConfigError) as info:
        resolve(raw)
    msg = str(info.value)
    assert msg.startswith("flow.shear_rate = ") and "flow.law = 'thin' does not use it" in msg \
        and "\n" not in msg, msg


def test_shear_rate_with_the_thin_law_is_refused_by_the_api():
    with pytest.raises(ParameterError, match="^shear_rate = 2.0: law = 'thin' does not use it"):
        fg.Silo(presets.case_b(), 50.0, 100, 60.0, 120, shear_rate=2.0)
    with pytest.raises(ParameterError, match="^shear_rate = 2.0: law = 'thin'"):
        FlowLaw("thin", shear_rate=2.0)


def test_the_thin_law_without_shear_rate_still_runs_and_resumes():
    """A resolved thin-law config holds the default shear rate (1): it reads back (resume,
    info) and builds a law whose filled rate is the default's, as before."""
    cfg = resolve({"flow": {"law": "thin", "exchange_depth": 1.0, "stop_angle": 32.0}})
    assert cfg["flow"]["shear_rate"] == 1.0
    import tomllib
    again = resolve(tomllib.loads(to_toml(cfg)))
    assert again == cfg
    model, _ = build(cfg)
    assert model.flow == FlowLaw("thin", 1.0, None, 32.0).with_shear(model.mixture.gamma)
    assert model.flow.shear_rate == model.mixture.gamma


# ------------------------------------------------------------------ 7. a fill that hardly rises
HUGE = {"silo": {"length": 100.0, "nx": 100}, "feed": {"J1": 60.0, "J2": 60.0},
        "run": {"rise": 20.0, "frames": 2, "vtk": False, "pictures": False}}


def test_a_fill_far_short_of_its_rise_says_so(tmp_path):
    """J = 120 v d in a cell 100 d wide: the rolling layer holds most of the feed, the heap
    never reaches the wall.  The note's numbers, from the books: the mean surface rises by
    the deposited volume over L, the heap line lies area_to_heap / L over the floor."""
    from fipy_granular.geometries.silo.schema import plan
    status, out, err = _cli("run", _write(tmp_path, HUGE), "-o", str(tmp_path / "run"))
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("done: ") and len(lines) == 2, out
    note = lines[1]
    assert note.startswith("note: run.rise = 20 d: the mean surface ends "), note
    assert "the heap never reached the wall" in note, note
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["notes"] == [note[len("note: "):]]
    mb = metrics["mass_balance"]
    deposited = mb["species1"]["deposited"] + mb["species2"]["deposited"]
    poured = mb["species1"]["poured"] + mb["species2"]["poured"]
    rolling = mb["species1"]["rolling"] + mb["species2"]["rolling"]
    rose = (deposited - plan(resolve(HUGE))["area_to_heap"]) / 100.0
    assert rose < 10.0  # less than half the rise
    said = float(re.search(r"ends ([\d.]+) d (below|over)", note).group(1))
    sign = -1.0 if " below " in note else 1.0
    assert sign * said == pytest.approx(rose, rel=5e-3, abs=5e-3)
    share = float(re.search(r"; ([\d.]+)% of the poured grains still roll", note).group(1))
    assert share == pytest.approx(100 * rolling / poured, rel=5e-3)
    assert any(line == "  " + note for line in summarise(tmp_path / "run")), \
        summarise(tmp_path / "run")


def test_an_ordinary_fill_has_no_note(tmp_path):
    """The same cell at J = 1 v d rises as asked: no note, no ``notes`` key."""
    raw = {**HUGE, "feed": {"J1": 0.5, "J2": 0.5}}
    status, out, err = _cli("run", _write(tmp_path, raw), "-o", str(tmp_path / "run"))
    assert status == 0 and len(out.splitlines()) == 1, (out, err)
    assert "notes" not in json.loads((tmp_path / "run" / "metrics.json").read_text())


def _write(tmp_path, raw):
    path = tmp_path / "c.toml"
    path.write_text(to_toml(resolve(raw), comments=False))
    return str(path)


# ------------------------------------------------------------------ 8. thick-law step estimates
#: laws of the estimate's test: the thick law at its default, the README's Makse law
#: (l = 1 d, s = 1 gamma, stopping at 32 degrees), hysteresis, and the thin law with a cap
#: and stopping
ESTIMATED = [{"law": "thick"}, {"law": "thick", "exchange_depth": 1.0, "stop_angle": 32.0},
             {"law": "thick", "stop_angle": 32.0, "start_angle": 36.0},
             {"law": "thin", "exchange_depth": 1.0, "stop_angle": 32.0}]
#: the factor the estimate must be within: the fast stepping's mean step is taken as 0.75
#: of the limit at the pour point (stepping.MEAN_STEP, the thin law's peaks); the thick
#: law's fill takes the whole limit (no peaks), so 1/0.75 = 1.33 too many, measured
FACTOR = 1.5


def _steps(raw):
    cfg = resolve(raw)
    model, plan = build(cfg)
    model.advance(plan["until"])
    return estimate(cfg)["steps"], model.steps


@pytest.mark.parametrize("law", ESTIMATED, ids=["thick", "makse", "hysteresis", "thin-capped"])
@pytest.mark.parametrize("stepping", ["fast", "reference"])
@pytest.mark.parametrize("geometry", ["silo", "cylinder"])
def test_the_step_estimate_of_a_flow_law_is_within_a_factor(law, stepping, geometry):
    """The dry run's steps against those the fill takes.  With stopping the reference
    step meets the stopping rate gamma (stop - theta) on the floor (up to 1.56 gamma at 32
    degrees, with start at 36: 1.63), which the estimate left out: 1.41-1.58 times too few
    steps, now 0.97 (config.flow.nominal_fastest in the model's reference_limit)."""
    raw = ({"silo": {"length": 60.0, "nx": 120}, "feed": {"J1": 0.5, "J2": 0.5},
            "run": {"rise": 10.0}} if geometry == "silo" else
           {"cylinder": {"radius": 30.0, "nr": 60}, "feed": {"Q1": 3.0, "Q2": 3.0},
            "run": {"rise": 3.0}})
    raw["flow"], raw["run"]["stepping"] = law, stepping
    est, taken = _steps(raw)
    assert 1 / FACTOR < taken / est < FACTOR, (est, taken)
    if stepping == "reference" and "stop_angle" in law:  # the stopping rate: within 5%
        assert abs(taken / est - 1.0) < 0.05, (est, taken)


def test_a_cap_without_stopping_says_its_estimate_may_be_far_too_low():
    """Where the cap binds without stopping R piles up (docs/model.md, section 6.10) and the
    steps with it: 77-92 times the estimate at J = 20 v d in a 60 d silo, measured; the
    dry run's note says so."""
    from fipy_granular.run.report import dry_run
    lines = dry_run({"flow": {"law": "thick", "exchange_depth": 1.0}}, measure=False)
    note = [line for line in lines if line.startswith("note: flow.exchange_depth")]
    assert len(note) == 1 and "step estimate" in note[0] and "far too low" in note[0], lines
