"""A fill, then its discharge, in one config (docs/model.md, section 5.4): one run, one
clock, checkpoints and resume across the boundary, bit for bit."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fipy_granular.cli import main
from fipy_granular.config.api import build, resolve
from fipy_granular.errors import ConfigError
from fipy_granular.io import load_checkpoint, read_pvd

CFG = {"silo": {"length": 30.0, "nx": 60},
       "run": {"rise": 10.0, "frames": 6, "vtk": False, "pictures": False},
       "discharge": {"outlet_width": 6.0}}


def test_the_fill_then_its_discharge_on_one_clock():
    """The discharge starts at the fill's end from all the fill poured (1e-12), and each
    species is conserved over the discharge (1e-10)."""
    cfg = resolve(CFG)
    model, plan = build(cfg)
    model.advance(model.t_fill)
    assert model.phase == 0 and model.t == model.t_fill  # its end is the fill's (its frame)
    poured = [sp["poured"] for sp in model.fill.mass_balance().values()]
    model.advance(plan["until"])
    np.testing.assert_allclose(model.discharge.filled, poured, rtol=1e-12)
    assert model.t == plan["until"] > model.t_fill
    for sp in model.discharge.mass_balance().values():
        assert abs(sp["relative_residual"]) < 1e-10
    assert model.discharge.discharged_fraction > 0.3


def test_pausing_anywhere_across_the_boundary_changes_nothing():
    """Chunks of 97 steps, each through state() into a new model (a checkpoint and a resume),
    some in the fill, one across its end, some in the discharge: the same arrays and steps
    as an uninterrupted run, bit for bit."""
    cfg = resolve(CFG)
    ref, plan = build(cfg)
    end = ref.t_fill + 0.3 * (plan["until"] - ref.t_fill)
    ref.advance(end)
    m, _ = build(cfg)
    phases = set()
    while m.t < end:
        m.advance(end, max_steps=97)
        state = m.state()
        phases.add(int(state["phase"]))
        m, _ = build(cfg)
        m.restore(state)
    assert phases == {0, 1}
    want, got = ref.state(), m.state()
    assert int(got["phase"]) == 1 and m.steps == ref.steps
    for k in want:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)


def test_a_fill_and_discharge_interrupted_in_the_fill_resumes_bit_for_bit(tmp_path):
    """Through the command line: SIGTERM while it fills, then --resume: the final checkpoint,
    outlet.csv and metrics equal an uninterrupted run's; metrics.json holds both."""
    cfg_file = tmp_path / "both.toml"
    cfg_file.write_text('[silo]\nlength = 30.0\nnx = 60\n[run]\nrise = 40.0\nframes = 6\n'
                        'vtk = true\npictures = false\ncheckpoint_seconds = 0.0\n'
                        '[discharge]\noutlet_width = 6.0\n')
    ref, out = tmp_path / "ref", tmp_path / "out"
    assert main(["run", str(cfg_file), "-o", str(ref), "--quiet"]) == 0
    proc = subprocess.Popen([sys.executable, "-m", "fipy_granular", "run",
                             str(cfg_file), "-o", str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:  # two frames of the fill written: it is stepping (the fill ends after frame 5)
            if len(read_pvd(out / "deposit.pvd")) >= 2:
                break
        except Exception:  # noqa: BLE001 - not written yet
            pass
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err, err
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert not meta["complete"] and int(state["phase"]) == 0
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    a, b = load_checkpoint(out / "checkpoint.npz")[0], load_checkpoint(ref / "checkpoint.npz")[0]
    for k in b:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert (out / "outlet.csv").read_bytes() == (ref / "outlet.csv").read_bytes()
    assert read_pvd(out / "deposit.pvd") == read_pvd(ref / "deposit.pvd")
    m = json.loads((out / "metrics.json").read_text())
    assert m["fill"]["mass_balance"]["species1"]["poured"] == pytest.approx(m["filled1"],
                                                                         rel=1e-12)
    assert abs(m["mass_balance"]["species1"]["relative_residual"]) < 1e-10
    assert "phi1_early" in m["outlet"]


def test_a_discharge_with_a_fill_named_and_a_silo_section_is_refused():
    with pytest.raises(ConfigError, match=r"^discharge\.fill = 'somewhere': beside \[silo\]"):
        resolve({"silo": {"length": 30.0}, "discharge": {"fill": "somewhere"}})


def test_a_following_discharge_checks_its_keys_against_the_fill():
    with pytest.raises(ConfigError, match="discharge.outlet_width = 40.0: an outlet wider"):
        resolve({**CFG, "discharge": {"outlet_width": 40.0}})
    with pytest.raises(ConfigError, match="discharge.fraction"):
        resolve({**CFG, "discharge": {"fraction": 1.5}})


def test_a_fill_named_beside_the_configs_own_fill_is_refused_naming_the_key(tmp_path, capsys):
    """A stranger's probe: [silo] with [discharge] fill = ... said 'a config describes one
    geometry', though [silo] + [discharge] is the documented pair; the fault is the key."""
    from fipy_granular.cli import main
    path = tmp_path / "both.toml"
    path.write_text('[silo]\nlength = 30.0\nnx = 60\n[discharge]\nfill = "elsewhere"\n')
    assert main(["run", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: discharge.fill = 'elsewhere'")
    assert not (tmp_path / "o").exists()
