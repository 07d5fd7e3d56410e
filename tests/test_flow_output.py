"""The flow laws' per-cell states in the ParaView output of the 2-D silo and the cylinder.

``P1`` (the percolated small grains of the rolling layer, ``percolation_speed``;
docs/model.md, section 6.10.1) and ``flowing`` (1 flowing, 0 static, ``start_angle``;
section 6.10.2) are point arrays of the surface line (``surface.pvd``) exactly when the
law has them; each frame holds the model's state at the frame's time, bit for bit
(float64); the dry run's disk estimate counts them and still bounds the files; ``info``
and ``redraw`` read such a directory.  Without the keys the line is the one it always was
(five arrays; the bytes are compared with main's files by the lead's check,
``scripts/same_results.py`` and a default run's ``.vtp`` files).
"""

import numpy as np
import pytest

from fipy_granular import presets
from fipy_granular.geometries.cylinder.model import CylindricalSilo
from fipy_granular.geometries.silo.model import Silo
from fipy_granular.io.vtk import SURFACE_ARRAYS, read_pvd, surface_arrays
from fipy_granular.physics.flow import FlowLaw

#: the law's keys (model units) -> the states its surface line carries
LAWS = [({}, ()),
        ({"percolation_speed": 0.05}, ("P1",)),
        ({"stop_angle": 30.0, "start_angle": 36.0}, ("flowing",)),
        ({"stop_angle": 30.0, "start_angle": 36.0, "percolation_speed": 0.05},
         ("P1", "flowing"))]

#: both states (the SMALL fill of conftest, with a [flow] section; grain units)
FLOW = {"stop_angle": 30.0, "start_angle": 32.0, "percolation_speed": 0.02}


def _read(path):
    import pyvista as pv
    return pv.read(str(path))


def _frames(out, stem="surface"):
    """The datasets of a series, in order, with their times (the .pvd's)."""
    return [(t, _read(out / name)) for t, name in read_pvd(out / f"{stem}.pvd")]


def _silo(**flow):
    return Silo(presets.stratification(), 30.0, 60, 40.0, 80, feed=(0.6, 0.4), **flow)


def _cylinder(**flow):
    return CylindricalSilo(presets.stratification(), 20.0, 40, 30.0, 60, feed=(5.0, 3.0),
                           **flow)


def _captured(model, until, out):
    """Run ``model`` to ``until`` writing 4 frames into ``out``; the state it had at each
    frame after the start, captured as the frame was written."""
    seen = []
    model.run(until, output=out, every=until / 4, on_frame=lambda m: seen.append(
        (m.t, m.P1.copy(), m.flowing.copy(), m.h.copy())))
    return seen


@pytest.mark.parametrize("make", [_silo, _cylinder], ids=["silo", "cylinder"])
@pytest.mark.parametrize("flow,states", LAWS, ids=["paper", "percolation", "hysteresis", "both"])
def test_the_arrays_are_there_exactly_when_the_law_has_them(make, flow, states):
    """The surface line's point arrays are the five it always had, then the law's states (in
    the law's order), nothing else; the section/deposit arrays do not change with the law."""
    model = make(flow=FlowLaw(**flow))
    assert model.flow.cell_states == states
    frame = model.frame_datasets()
    line, ext = frame["surface"]
    assert ext == "vtp"
    assert list(line.point_data.keys()) == list(SURFACE_ARRAYS) + list(states)
    assert surface_arrays(states) == SURFACE_ARRAYS + states
    plain = make().frame_datasets()["deposit"][0]
    assert list(frame["deposit"][0].cell_data.keys()) == list(plain.cell_data.keys())


@pytest.mark.parametrize("make,until", [(_silo, 60.0), (_cylinder, 60.0)],
                         ids=["silo", "cylinder"])
def test_each_frame_holds_the_state_at_its_time(tmp_path, make, until):
    """Both states on: frame k of ``surface.pvd`` is the model at the frame's time (P1,
    flowing and h as the model held them, bit for bit); frame 0 is the start (nothing has
    percolated, every cell static); the frame written at the end is ``model.P1`` and
    ``model.flowing``.  The states are not trivial (P1 > 0 somewhere and below R1
    somewhere, some cell flowing), so a line written from the wrong arrays fails."""
    model = make(flow=FlowLaw(**FLOW))
    seen = _captured(model, until, tmp_path / "out")
    frames = _frames(tmp_path / "out")
    assert len(frames) == len(seen) + 1 == 5
    t0, first = frames[0]
    assert t0 == 0.0
    assert np.array_equal(first.point_data["P1"], np.zeros(model.P1.size))
    assert np.array_equal(first.point_data["flowing"], np.zeros(model.P1.size))
    for (t, line), (tm, P1, flowing, h) in zip(frames[1:], seen):
        assert t == tm == float(line.field_data["time"][0])
        assert np.array_equal(line.point_data["P1"], P1)
        assert np.array_equal(line.point_data["flowing"], flowing)
        assert np.array_equal(line.point_data["h"], h)
        assert np.array_equal(line.points[:, 1], h)
    last = frames[-1][1]
    assert frames[-1][0] == model.t == until
    assert np.array_equal(last.point_data["P1"], model.P1)
    assert np.array_equal(last.point_data["flowing"], model.flowing)
    assert np.array_equal(last.point_data["R1"], model.R1)
    assert np.any(model.P1 > 0.0) and np.any(model.P1 < 0.99 * model.R1)
    assert set(np.unique(last.point_data["flowing"])) <= {0.0, 1.0}
    assert any(np.any(line.point_data["flowing"] == 1.0) for _, line in frames)


def _small(flow=None, **run):
    """The SMALL fill (60 x 24 cells, 3 frames), resolved."""
    from fipy_granular.config.api import resolve
    raw = {"mixture": {"preset": "stratification"}, "silo": {"length": 30.0, "nx": 60},
           "run": {"rise": 6.0, "frames": 3, "pictures": False, **run}}
    if flow:
        raw["flow"] = dict(flow)
    return resolve(raw)


def _job(tmp_path, name, flow=None, **run):
    """The SMALL fill as ``fipy-granular run`` runs it: its directory and config."""
    from fipy_granular.run.job import run_job
    cfg = _small(flow, **run)
    out = tmp_path / name
    run_job(cfg, output=out, quiet=True)
    return out, cfg


def _written(out, suffixes):
    return sum(p.stat().st_size for p in out.iterdir() if p.suffix in suffixes)


@pytest.mark.parametrize("output", ["vtk", "xdmf"])
def test_a_configured_run_writes_them_counts_them_and_info_and_redraw_read_it(tmp_path,
                                                                           output):
    """``fipy-granular run`` of a config with both keys (VTK, or the deposit as XDMF: the
    surface line is VTK either way): every surface frame has P1 and flowing, the last one
    the checkpoint's (the final state); the estimate counts exactly two more float64
    arrays of nx points per frame than the same config without the keys, and still bounds
    the files on disk; ``info`` says the run is complete and ``redraw`` draws its pictures."""
    from fipy_granular.config.api import estimate
    from fipy_granular.io.checkpoint import load_checkpoint
    from fipy_granular.io.vtk import surface_line_bytes
    from fipy_granular.run.job import redraw
    from fipy_granular.run.report import summarise
    out, cfg = _job(tmp_path, "flow", FLOW, output=output)
    nx = cfg["silo"]["nx"]
    frames = _frames(out)
    assert len(frames) == cfg["run"]["frames"] + 1
    for _, line in frames:
        assert list(line.point_data.keys()) == list(SURFACE_ARRAYS) + ["P1", "flowing"]
        raw = sum(np.asarray(line.point_data[n]).nbytes for n in line.point_data.keys())
        assert raw + line.points.astype(float).nbytes == surface_line_bytes(nx, ("P1", "flowing"))
    state, _ = load_checkpoint(out / "checkpoint.npz")
    assert np.array_equal(frames[-1][1].point_data["P1"], state["P1"])
    assert np.array_equal(frames[-1][1].point_data["flowing"], state["flowing"])
    assert np.any(state["P1"] > 0.0)
    est = estimate(cfg)
    assert est["frame_bytes"] - estimate(_small(output=output))["frame_bytes"] == 2 * 8 * nx
    assert _written(out, (".vti", ".vtp", ".pvd", ".h5", ".xdmf")) <= \
        est["disk_bytes"] - 2 * est["checkpoint_bytes"]
    lines = summarise(out)
    assert any("state: complete" in line for line in lines), lines
    assert redraw(out) == ["deposit.png", "profiles.png"]
    assert (out / "deposit.png").stat().st_size > 0


def test_the_cylinder_estimate_counts_them_and_bounds_the_files(tmp_path):
    """A cylinder run with both keys: the dry run's frame is the writer's
    (``output.frame_bytes``, two float64 arrays of nr points more than without the keys),
    each surface frame holds them, and the series on disk fits the disk estimate."""
    from fipy_granular.config.api import estimate, resolve
    from fipy_granular.geometries.cylinder.output import frame_bytes
    from fipy_granular.run.job import run_job
    raw = {"mixture": {"preset": "stratification"},
           "cylinder": {"radius": 20.0, "nr": 40, "initial": "heap"},
           "feed": {"Q1": 3.0, "Q2": 3.0},
           "run": {"rise": 4.0, "frames": 3, "pictures": False, "view3d": False},
           "flow": dict(FLOW)}
    cfg = resolve(raw)
    out = tmp_path / "cyl"
    run_job(cfg, output=out, quiet=True)
    c = cfg["cylinder"]
    est = estimate(cfg)
    assert est["frame_bytes"] == frame_bytes(c["nr"], c["nz"], ("P1", "flowing"))
    plain = resolve({k: v for k, v in raw.items() if k != "flow"})
    assert est["frame_bytes"] - estimate(plain)["frame_bytes"] == 2 * 8 * c["nr"]
    frames = _frames(out)
    assert len(frames) == cfg["run"]["frames"] + 1
    for _, line in frames:
        assert list(line.point_data.keys()) == list(SURFACE_ARRAYS) + ["P1", "flowing"]
    deposit = _read(out / read_pvd(out / "deposit.pvd")[-1][1])
    raw_section = sum(np.asarray(deposit.cell_data[n]).nbytes for n in deposit.cell_data.keys())
    assert raw_section == 8 * 8 * c["nr"] * c["nz"]  # SECTION_FIELDS, counted as written
    assert _written(out, (".vti", ".vtp", ".pvd")) <= est["disk_bytes"] - \
        2 * est["checkpoint_bytes"]


def test_unknown_states_are_refused_in_one_line():
    from fipy_granular.errors import ParameterError
    with pytest.raises(ParameterError, match=r"^states = \['P2'\]: distinct names from P1, "
                                             r"flowing$"):
        surface_arrays(("P2",))
    with pytest.raises(ParameterError, match=r"^states = \['P1', 'P1'\]"):
        surface_arrays(("P1", "P1"))


def test_a_resumed_run_writes_the_same_surface_files(tmp_path, monkeypatch):
    """A run with both keys stopped by SIGTERM after its second frame (the checkpoint holds
    P1 and flowing) and resumed writes every surface and deposit file, byte for byte, as
    the run that was not stopped (the frames after the resume read the restored states)."""
    import os
    import signal
    from fipy_granular.geometries.silo.geometry import SiloGeometry
    from fipy_granular.run.job import Interrupted, run_job
    ref, cfg = _job(tmp_path, "ref", FLOW)
    original = SiloGeometry.frame_writers

    def stopping(self, out, frames, cfg, interrupt=None):
        written = []

        def stop(m):
            written.append(m.t)
            if len(written) == 2:
                os.kill(os.getpid(), signal.SIGTERM)
        return original(self, out, frames, cfg, interrupt) + [stop]
    monkeypatch.setattr(SiloGeometry, "frame_writers", stopping)
    out = tmp_path / "out"
    with pytest.raises(Interrupted):
        run_job(cfg, output=out, quiet=True)
    assert len(read_pvd(out / "surface.pvd")) == 2
    monkeypatch.setattr(SiloGeometry, "frame_writers", original)
    run_job(output=out, resume=True, quiet=True)
    names = sorted(p.name for p in ref.iterdir() if p.suffix in (".vti", ".vtp", ".pvd"))
    assert len(names) == 2 * (cfg["run"]["frames"] + 1) + 2
    for name in names:
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name
