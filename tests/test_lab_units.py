"""Physical units in configs: the same fill in grain units and in lab units is the same run."""

import json

import numpy as np

from fipy_granular.cli import main
from fipy_granular.config import load, resolve, to_toml
from fipy_granular.io import load_checkpoint

GRAIN = """
[mixture]
preset = "stratification"
[silo]
length = 30.0
nx = 60
[feed]
J1 = 0.5
J2 = 0.5
[run]
rise = 6.0
frames = 4
"""

# d = 0.8 mm, v = sqrt(g d): 30 d = 24 mm, and J = 0.5 v d is q = 0.5 v d (mm^2/s)
_V = (9.81 * 0.8e-3) ** 0.5
LAB = f"""
[units]
grain_size = "0.8 mm"
[mixture]
preset = "stratification"
[silo]
length = "24 mm"
nx = 60
[feed]
J1 = "{0.5 * _V * 0.8e-3 * 1e6!r} mm^2/s"
J2 = "{0.5 * _V * 0.8e-3 * 1e6!r} mm^2/s"
[run]
rise = "4.8 mm"
frames = 4
"""


def test_grain_and_lab_units_give_the_same_run(tmp_path):
    (tmp_path / "grain.toml").write_text(GRAIN)
    (tmp_path / "lab.toml").write_text(LAB)
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(tmp_path / "grain.toml"), "-o", str(a), "--quiet"]) == 0
    assert main(["run", str(tmp_path / "lab.toml"), "-o", str(b), "--quiet"]) == 0
    sa, sb = load_checkpoint(a / "checkpoint.npz")[0], load_checkpoint(b / "checkpoint.npz")[0]
    assert sa["steps"] == sb["steps"]
    for k in ("h", "R1", "R2", "vol1", "vol2"):
        np.testing.assert_allclose(sa[k], sb[k], rtol=0, atol=1e-12)
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert ma["layers"] == mb["layers"] and ma["mass_balance"] == mb["mass_balance"]
    # the lab run also reports its numbers in lab units: L = 24 mm
    assert abs(mb["config_physical"]["silo.length"]["value"] - 0.024) < 1e-15
    assert "physical" in mb and "physical" not in ma


def test_the_resolved_config_keeps_both_forms_and_reads_back(tmp_path):
    path = tmp_path / "lab.toml"
    path.write_text(LAB)
    cfg = load(path)
    assert abs(cfg["silo"]["length"] - 30.0) < 1e-12 and "units" in cfg
    text = to_toml(cfg)
    assert "length = 30.0" in text and "(= 0.024 m)" in text and "[units]" in text
    again = tmp_path / "again.toml"
    again.write_text(text)
    assert load(again) == cfg


def test_wrong_dimensions_get_one_line_naming_the_key(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(LAB.replace('J1 = "', 'J1 = "3 mm" # "'))
    assert main(["run", str(path), "-o", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "feed.J1" in err and "area per time" in err
    assert not (tmp_path / "o").exists()
    path.write_text(GRAIN.replace("length = 30.0", 'length = "24 mm"'))
    assert main(["run", str(path), "-o", str(tmp_path / "o"), "--quiet"]) == 2
    assert "grain_size" in capsys.readouterr().err


def test_info_shows_physical_values(tmp_path, capsys):
    (tmp_path / "lab.toml").write_text(LAB)
    out = tmp_path / "b"
    assert main(["run", str(tmp_path / "lab.toml"), "-o", str(out), "--quiet"]) == 0
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "in physical units" in text and "silo.length = 0.024 m" in text
    resolve(load(out / "config.toml"))  # a resolved config resolves again
