"""A fill with ``silo.surface_renewal = "stacked"`` (docs/model.md, section 6.11): its
discharge's surface flow renews the surface layer as "mixed" only, so it is refused in one
line naming the key (exit status 2), never run silently with the other closure; with the
slides (no surface layer) it runs."""

import json

from fipy_granular.cli import main
from fipy_granular.run.job import run_job

STACKED = {"silo": {"length": 20.0, "nx": 40, "surface_renewal": "stacked"},
           "run": {"rise": 6.0, "frames": 2, "vtk": False, "pictures": False}}
KEY = "silo.surface_renewal = 'stacked'"


def test_a_stacked_fill_is_refused_with_the_surface_flow_and_runs_with_the_slides(
        tmp_path, capsys):
    fill = tmp_path / "fill"
    run_job(STACKED, output=fill, quiet=True)
    before = sorted(p.name for p in fill.iterdir())
    out = tmp_path / "out"
    assert main(["discharge", str(fill), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and KEY in err, err
    assert not out.exists() and sorted(p.name for p in fill.iterdir()) == before
    assert main(["discharge", str(fill), "-o", str(out), "--quiet", "--no-surface-flow",
                 "--outlet-width", "6"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["surface_flow"] is False and m["discharged1"] + m["discharged2"] > 0


def test_a_stacked_fill_followed_by_its_discharge_in_one_config_is_refused(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[silo]\nlength = 20.0\nnx = 40\nsurface_renewal = "stacked"\n\n'
                   "[run]\nrise = 6.0\nframes = 2\nvtk = false\npictures = false\n\n"
                   "[discharge]\noutlet_width = 6.0\n")
    assert main(["run", str(cfg), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and KEY in err, err
