"""File output under faults: atomic verified writes, untrusted checkpoints and series,
output directories the package owns (marker, lock, careful overwrite).

Faults are simulated (no root needed): ``os.write``/``os.replace``/``os.fsync``
raising ``OSError(ENOSPC/EROFS/EACCES/EDQUOT)``, a writer that silently
truncates, a spawned process holding a directory's lock.
"""

import errno
import io
import json
import multiprocessing
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fipy_granular.errors import CheckpointError, OutputError, WriteError
from fipy_granular.io import atomic as atomic_mod
from fipy_granular.io import checkpoint as ckpt_mod
from fipy_granular.io import outdir as outdir_mod
from fipy_granular.io import vtk as vtk_mod
from fipy_granular.io import (LOCK_NAME, MARKER, OutputDirectory, VTKSeries, atomic_write_bytes,
                              atomic_write_text, load_checkpoint, read_marker, read_pvd,
                              save_checkpoint)
from fipy_granular.io.ledger import LEDGER


def one_line(exc):
    text = str(exc.value if hasattr(exc, "value") else exc)
    assert "\n" not in text and text.strip() == text and text, text
    return text


def no_temp_files(directory):
    return [p.name for p in Path(directory).iterdir() if p.name.endswith(".tmp")
            or ".tmp" in p.name]


# --------------------------------------------------------------------------- atomic writes
def test_atomic_write_text_replaces_and_leaves_no_temp(tmp_path):
    target = tmp_path / "metrics.json"
    atomic_write_text(target, "one\n")
    atomic_write_text(target, "two\n")
    assert target.read_text() == "two\n"
    assert no_temp_files(tmp_path) == []
    assert os.stat(target).st_mode & 0o777 != 0o600  # not mkstemp's private mode
    # still importable from where job.py and cli.py take it
    from fipy_granular.io.vtk import atomic_write_text as again
    assert again is atomic_write_text


def test_temp_names_are_unique_and_in_the_target_directory(tmp_path, monkeypatch):
    seen = []
    real = os.replace

    def spy(src, dst):
        seen.append(Path(src))
        return real(src, dst)

    monkeypatch.setattr(atomic_mod.os, "replace", spy)
    atomic_write_bytes(tmp_path / "checkpoint.npz", b"a")
    atomic_write_bytes(tmp_path / "checkpoint.npz", b"b")
    assert len(set(seen)) == 2
    for p in seen:
        assert p.parent == tmp_path
        assert p.name.startswith(".checkpoint.npz.") and p.name.endswith(".tmp")


@pytest.mark.parametrize("where, code", [("write", errno.ENOSPC), ("write", errno.EDQUOT),
                                         ("fsync", errno.EIO), ("replace", errno.EACCES),
                                         ("mkstemp", errno.EROFS)])
def test_oserror_keeps_the_old_file_and_names_file_and_errno(tmp_path, monkeypatch, where, code):
    target = tmp_path / "config.toml"
    atomic_write_text(target, "good = 1\n")

    def boom(*a, **k):
        raise OSError(code, os.strerror(code))

    if where == "mkstemp":
        monkeypatch.setattr(atomic_mod.tempfile, "mkstemp", boom)
    else:
        monkeypatch.setattr(atomic_mod.os, where, boom)
    with pytest.raises(WriteError) as exc:
        atomic_write_text(target, "bad = 2\n" * 1000)
    text = one_line(exc)
    assert "config.toml" in text and errno.errorcode[code] in text
    monkeypatch.undo()
    assert target.read_text() == "good = 1\n"
    assert no_temp_files(tmp_path) == []


def test_a_silently_short_write_is_caught_before_the_rename(tmp_path, monkeypatch):
    """A writer that reports success but leaves a truncated file (a full disk seen late)."""
    target = tmp_path / "metrics.json"
    atomic_write_text(target, "{}\n")
    real = os.write
    monkeypatch.setattr(atomic_mod.os, "write", lambda fd, data: real(fd, data[:len(data) // 2])
                        and len(data))
    with pytest.raises(WriteError) as exc:
        atomic_write_text(target, "x" * 10000)
    assert "metrics.json" in one_line(exc)
    monkeypatch.undo()
    assert target.read_text() == "{}\n"
    assert no_temp_files(tmp_path) == []


def test_vtk_xml_file_must_end_with_vtkfile(tmp_path):
    with pytest.raises(WriteError) as exc:
        atomic_write_text(tmp_path / "deposit.pvd", "<VTKFile><Collection>")
    assert "</VTKFile>" in one_line(exc)
    assert not (tmp_path / "deposit.pvd").exists()
    atomic_write_text(tmp_path / "deposit.pvd", "<VTKFile/>\n</VTKFile>\n  ")


# --------------------------------------------------------------------------- VTK series
def small_datasets(value):
    import pyvista as pv
    grid = pv.ImageData(dimensions=(4, 3, 1))
    grid.cell_data["phi1"] = np.full(6, float(value))
    line = pv.lines_from_points(np.column_stack([np.arange(3.0), np.zeros(3), np.zeros(3)]))
    line.point_data["h"] = np.full(3, float(value))
    return {"deposit": (grid, "vti"), "surface": (line, "vtp")}


def test_series_writes_frames_and_pvd(tmp_path):
    import pyvista as pv
    series = VTKSeries(tmp_path)
    for t in (0.0, 1.0, 2.0):
        names = series.write_datasets(t, small_datasets(t))
    assert names == {"deposit": "deposit_00002.vti", "surface": "surface_00002.vtp"}
    assert series.frames == [0.0, 1.0, 2.0]
    assert read_pvd(tmp_path / "deposit.pvd") == [(0.0, "deposit_00000.vti"),
                                                   (1.0, "deposit_00001.vti"),
                                                   (2.0, "deposit_00002.vti")]
    assert [n for _, n in read_pvd(tmp_path / "surface.pvd")][-1] == "surface_00002.vtp"
    assert pv.read(tmp_path / "deposit_00002.vti").cell_data["phi1"][0] == 2.0
    assert no_temp_files(tmp_path) == []


def test_full_disk_during_a_frame_keeps_the_last_good_frame_and_pvd(tmp_path, monkeypatch):
    import pyvista as pv
    series = VTKSeries(tmp_path)
    series.write_datasets(0.0, small_datasets(0))
    series.write_datasets(1.0, small_datasets(1))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real, calls = os.write, []

    def full(fd, data):
        calls.append(1)
        if len(calls) > 1:  # the deposit frame goes through, the surface frame hits ENOSPC
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(atomic_mod.os, "write", full)
    with pytest.raises(WriteError) as exc:
        series.write_datasets(2.0, small_datasets(2))
    text = one_line(exc)
    assert "surface_00002.vtp" in text and "ENOSPC" in text and "kept" in text
    monkeypatch.undo()
    assert series.frames == [0.0, 1.0]
    for name in ("deposit.pvd", "surface.pvd", "deposit_00001.vti", "surface_00001.vtp"):
        assert (tmp_path / name).read_bytes() == before[name]
    assert [t for t, _ in read_pvd(tmp_path / "deposit.pvd")] == [0.0, 1.0]
    assert pv.read(tmp_path / "surface_00001.vtp").point_data["h"][0] == 1.0
    assert no_temp_files(tmp_path) == []


def test_truncating_vtk_writer_is_caught_and_the_good_frame_kept(tmp_path, monkeypatch):
    """VTK only logs a full disk: a truncated file must never be renamed over a good frame."""
    series = VTKSeries(tmp_path)
    series.write_datasets(0.0, small_datasets(0))
    series.write_datasets(1.0, small_datasets(1))
    good = (tmp_path / "deposit_00001.vti").read_bytes()
    real = vtk_mod.serialize_dataset
    monkeypatch.setattr(vtk_mod, "serialize_dataset", lambda d, e: real(d, e)[:200])
    resumed = VTKSeries(tmp_path, frames=[0.0, 1.0])
    with pytest.raises(WriteError) as exc:
        resumed.write_datasets(1.0, small_datasets(9))  # re-writes frame 1
    assert "deposit_00001.vti" in one_line(exc) and "</VTKFile>" in str(exc.value)
    assert (tmp_path / "deposit_00001.vti").read_bytes() == good
    assert resumed.frames == [0.0, 1.0]
    assert no_temp_files(tmp_path) == []


def test_resume_uses_the_given_frames_never_the_pvd_on_disk(tmp_path):
    series = VTKSeries(tmp_path)
    for t in (0.0, 1.0, 2.0, 3.0):
        series.write_datasets(t, small_datasets(t))
    (tmp_path / "deposit.pvd").write_text('<!DOCTYPE x [<!ENTITY a "aaaa">]><VTKFile>&a;')
    resumed = VTKSeries(tmp_path, frames=[0.0, 1.0, 2.0, 3.0])
    assert resumed.frames == [0.0, 1.0, 2.0, 3.0]
    resumed.write_datasets(2.0, small_datasets(2))  # a checkpoint from t = 2: frames >= 2 dropped
    assert resumed.frames == [0.0, 1.0, 2.0]
    assert [t for t, _ in read_pvd(tmp_path / "deposit.pvd")] == [0.0, 1.0, 2.0]
    assert read_pvd(tmp_path / "surface.pvd")[-1] == (2.0, "surface_00002.vtp")


def test_dataset_stems_and_kinds_are_plain(tmp_path):
    series = VTKSeries(tmp_path)
    grid = small_datasets(0)["deposit"][0]
    for bad in ({"../evil": (grid, "vti")}, {"a/b": (grid, "vti")}, {"deposit": (grid, "exe")}):
        with pytest.raises(ValueError):
            series.write_datasets(0.0, bad)
    with pytest.raises(ValueError):
        series.write_datasets(float("nan"), small_datasets(0))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("frames", [[0.0, float("nan")], [1.0, 0.0], ["0"], "012", [True],
                                    [float("inf")], {"a": 1}, 5])
def test_bad_frame_lists_from_a_checkpoint_are_refused(tmp_path, frames):
    with pytest.raises(CheckpointError) as exc:
        VTKSeries(tmp_path, frames=frames)
    one_line(exc)


def test_silo_datasets_and_write(tmp_path):
    import pyvista as pv
    from fipy_granular import presets
    from fipy_granular.geometries.silo.model import Silo
    from fipy_granular.geometries.silo.output import silo_datasets
    silo = Silo(presets.case_c(), 20.0, 10, 40.0, 10, initial="heap")
    ds = silo_datasets(silo)
    assert set(ds) == {"deposit", "surface"} and ds["deposit"][1] == "vti"
    names = VTKSeries(tmp_path).write_datasets(silo.t, silo_datasets(silo))
    grid = pv.read(tmp_path / names["deposit"])
    np.testing.assert_array_equal(grid.cell_data["fill"].reshape(silo.ny, silo.nx),
                                  silo.deposit.fields()["fill"])


HOSTILE_PVD = {
    "billion laughs": '<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">'
                      '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]><VTKFile>&b;</VTKFile>',
    "external entity": '<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]><VTKFile>&e;'
                       '</VTKFile>',
    "traversal": '<VTKFile><Collection><DataSet timestep="0" file="../../etc/passwd"/>'
                 '</Collection></VTKFile>',
    "absolute": '<VTKFile><Collection><DataSet timestep="0" file="/etc/passwd"/>'
                '</Collection></VTKFile>',
    "subdirectory": '<VTKFile><Collection><DataSet timestep="0" file="a/b.vti"/>'
                    '</Collection></VTKFile>',
    "no file": '<VTKFile><Collection><DataSet timestep="0"/></Collection></VTKFile>',
    "nan time": '<VTKFile><Collection><DataSet timestep="nan" file="a.vti"/>'
                '</Collection></VTKFile>',
    "inf time": '<VTKFile><Collection><DataSet timestep="-inf" file="a.vti"/>'
                '</Collection></VTKFile>',
    "text time": '<VTKFile><Collection><DataSet timestep="soon" file="a.vti"/>'
                 '</Collection></VTKFile>',
    "other element": '<VTKFile><Collection><Script/></Collection></VTKFile>',
    "wrong root": '<html/>',
    "not xml": 'PK\x03\x04 garbage',
    "utf-16 doctype": '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE l [<!ENTITY a "a">]>'
                      '<VTKFile>&a;</VTKFile>',
}


@pytest.mark.parametrize("case", sorted(HOSTILE_PVD))
def test_read_pvd_refuses_hostile_files(tmp_path, case):
    path = tmp_path / "deposit.pvd"
    text = HOSTILE_PVD[case]
    path.write_bytes(text.encode("utf-16") if case.startswith("utf-16") else text.encode())
    with pytest.raises(CheckpointError) as exc:
        read_pvd(path)
    assert "deposit.pvd" in one_line(exc)


def test_read_pvd_size_cap(tmp_path):
    path = tmp_path / "deposit.pvd"
    path.write_text("<VTKFile>" + " " * 5000 + "</VTKFile>")
    with pytest.raises(CheckpointError) as exc:
        read_pvd(path, max_bytes=1000)
    assert "larger than" in one_line(exc)
    assert read_pvd(path) == []


# --------------------------------------------------------------------------- checkpoints
SPEC = {"t": ((), "f", 0.0, None), "steps": ((), "i", 0, None),
        "h": ((4,), "f", 0.0, None), "vol1": ((3, 4), "f", 0.0, None),
        "top": ((4,), "i", 0, 3)}


def good_state():
    return dict(t=1.5, steps=7, h=np.ones(4), vol1=np.zeros((3, 4)),
                top=np.array([0, 1, 2, 3], dtype=np.int64))


def npz_bytes(members, meta='{"a": 1}'):
    """A crafted npz: ``members`` maps names to arrays (or raw bytes of a member)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        items = dict(members)
        if meta is not None:
            items.setdefault("_meta", np.array(meta))
        for name, value in items.items():
            if isinstance(value, bytes):
                zf.writestr(name if name.endswith(".npy") else name + ".npy", value)
                continue
            b = io.BytesIO()
            np.lib.format.write_array(b, np.asanyarray(value), allow_pickle=True)
            zf.writestr(name + ".npy", b.getvalue())
    return buf.getvalue()


def with_(**changes):
    state = good_state()
    for k, v in changes.items():
        if v is None:
            del state[k]
        else:
            state[k] = v
    return npz_bytes(state)


def truncated_zip():
    data = npz_bytes(good_state())
    return data[:len(data) // 2]


def short_member():
    raw = io.BytesIO()
    np.lib.format.write_array(raw, np.ones(4))
    return npz_bytes({**good_state(), "h": raw.getvalue()[:-8]})


def bad_crc():
    data = bytearray(npz_bytes(good_state()))
    i = data.find(np.ones(4).tobytes())
    data[i] ^= 0xFF
    return bytes(data)


def deflate_bomb():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for k, v in {**good_state(), "_meta": np.array("{}")}.items():
            b = io.BytesIO()
            np.lib.format.write_array(b, np.asarray(v))
            zf.writestr(k + ".npy", b.getvalue())
        zf.writestr("pad.npy", b"\0" * (64 * 2**20))
    return buf.getvalue()


def npy_header(descr, shape, version=(1, 0), data=b""):
    raw = io.BytesIO()
    header = {"descr": descr, "fortran_order": False, "shape": shape}
    if version == (1, 0):
        np.lib.format.write_array_header_1_0(raw, header)
    else:
        np.lib.format.write_array_header_2_0(raw, header)
    out = raw.getvalue() + data
    if version not in ((1, 0), (2, 0)):
        out = out[:6] + bytes(version) + out[8:]
    return out


CRAFTED = {
    "huge shape claim": lambda: npz_bytes({**good_state(),
                                           "h": npy_header("<f8", (10**15,), data=b"\0" * 32)}),
    "npy version 9": lambda: npz_bytes({**good_state(),
                                        "h": npy_header("<f8", (4,), (9, 0), b"\0" * 32)}),
    "bad npy header": lambda: npz_bytes({**good_state(),
                                         "h": b"\x93NUMPY\x01\x00\x10\x00{'descr': 1, }   \n"}),
    "pickled object": lambda: npz_bytes({**good_state(), "h": npy_header("|O", (4,),
                                                                         data=b"\x80\x04N." * 8)}),
    "missing key": lambda: with_(h=None),
    "extra key": lambda: with_(extra=np.ones(2)),
    "wrong shape": lambda: with_(h=np.ones(3)),
    "wrong ndim": lambda: with_(vol1=np.zeros(12)),
    "scalar as array": lambda: with_(t=np.array([1.5])),
    "wrong dtype float32": lambda: with_(h=np.ones(4, dtype=np.float32)),
    "wrong dtype int for float": lambda: with_(h=np.ones(4, dtype=np.int64)),
    "float for int": lambda: with_(top=np.zeros(4)),
    "object dtype": lambda: with_(h=np.array([1, "x", None, 2.0], dtype=object)),
    "structured dtype": lambda: with_(h=np.zeros(4, dtype=[("a", "f8")])),
    "nan": lambda: with_(h=np.array([1.0, np.nan, 1.0, 1.0])),
    "inf": lambda: with_(vol1=np.full((3, 4), np.inf)),
    "negative volume": lambda: with_(vol1=-np.ones((3, 4))),
    "negative time": lambda: with_(t=-1.0),
    "top 10**9": lambda: with_(top=np.array([0, 10**9, 0, 0])),
    "top -5": lambda: with_(top=np.array([0, -5, 0, 0])),
    "not a zip": lambda: b"this is not a checkpoint at all\n" * 10,
    "empty file": lambda: b"",
    "truncated zip": truncated_zip,
    "short member": short_member,
    "bad crc": bad_crc,
    "not npy member": lambda: npz_bytes({**good_state(), "h": b"hello, not an npy file"}),
    "member in a subdirectory": lambda: npz_bytes({**good_state(), "../h": np.ones(4)}),
    "no meta": lambda: npz_bytes(good_state(), meta=None),
    "meta not json": lambda: npz_bytes(good_state(), meta="{not json"),
    "meta not a dict": lambda: npz_bytes(good_state(), meta="[1, 2, 3]"),
    "meta not a string": lambda: npz_bytes({**good_state(), "_meta": np.arange(3)}),
    "meta huge": lambda: npz_bytes(good_state(), meta='{"a": "' + "x" * 2**20 + '"}'),
    "meta deep": lambda: npz_bytes(good_state(), meta="[" * 100000 + "]" * 100000),
    "deflate bomb": deflate_bomb,
}


@pytest.mark.parametrize("case", sorted(CRAFTED))
def test_crafted_checkpoints_give_checkpoint_error(tmp_path, case):
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(CRAFTED[case]())
    with pytest.raises(CheckpointError) as exc:
        load_checkpoint(path, spec=SPEC, max_bytes=8 * 2**20)
    assert one_line(exc).startswith("checkpoint.npz: ")


def test_fortran_order_and_big_endian_are_fine(tmp_path):
    state = good_state()
    state["vol1"] = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    state["h"] = np.ones(4).astype(">f8")
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(npz_bytes(state))
    got, _ = load_checkpoint(path, spec=SPEC)
    np.testing.assert_array_equal(got["vol1"], np.arange(12.0).reshape(3, 4))
    assert got["h"].dtype == np.float64 and got["h"].dtype.isnative


def test_crafted_variants_are_many():
    assert len(CRAFTED) >= 20


def test_messages_name_array_shape_and_bound(tmp_path):
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(with_(h=np.ones(3)))
    with pytest.raises(CheckpointError, match=r"^checkpoint.npz: array 'h' has shape \(3,\), "
                                              r"expected \(4,\)$"):
        load_checkpoint(path, spec=SPEC)
    path.write_bytes(with_(top=np.array([0, 10**9, 0, 0])))
    with pytest.raises(CheckpointError, match="'top' holds 1000000000, above its upper bound 3"):
        load_checkpoint(path, spec=SPEC)


def test_huge_file_is_refused_before_it_is_read(tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, good_state(), {"a": 1})
    monkeypatch.setattr(ckpt_mod.zipfile, "ZipFile", lambda *a, **k: pytest.fail("opened"))
    with pytest.raises(CheckpointError, match="larger than the limit"):
        load_checkpoint(path, spec=SPEC, max_bytes=100)
    with pytest.raises(CheckpointError, match="larger than the limit"):
        load_checkpoint(path, max_bytes=100)  # no spec: the cap still holds


def test_good_checkpoint_round_trips_with_and_without_spec(tmp_path):
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, good_state(), {"frames": [0.0, 1.0], "complete": False})
    for spec in (SPEC, None):
        state, meta = load_checkpoint(path, spec=spec)
        assert type(state["t"]) is float and type(state["steps"]) is int
        assert state["t"] == 1.5 and state["steps"] == 7
        np.testing.assert_array_equal(state["top"], [0, 1, 2, 3])
        assert state["top"].dtype == np.int64
        assert meta == {"frames": [0.0, 1.0], "complete": False}
    assert no_temp_files(tmp_path) == []


@pytest.mark.parametrize("case", ["not a zip", "object dtype", "meta not json", "truncated zip",
                                  "no meta", "missing key"])
def test_without_spec_bad_files_are_still_checkpoint_errors(tmp_path, case):
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(CRAFTED[case]() if case != "missing key" else with_(t=None))
    with pytest.raises(CheckpointError) as exc:
        load_checkpoint(path)
    one_line(exc)


def test_missing_checkpoint_is_a_checkpoint_error(tmp_path):
    with pytest.raises(CheckpointError, match="cannot be read"):
        load_checkpoint(tmp_path / "checkpoint.npz", spec=SPEC)
    with pytest.raises(CheckpointError, match="not a regular file"):
        load_checkpoint(tmp_path, spec=SPEC)


def test_save_checkpoint_full_disk_keeps_the_last_good_one(tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, good_state(), {"n": 1})

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic_mod.os, "write", full)
    state = good_state()
    state["t"] = 9.0
    with pytest.raises(WriteError) as exc:
        save_checkpoint(path, state, {"n": 2})
    text = one_line(exc)
    assert "checkpoint.npz" in text and "ENOSPC" in text
    monkeypatch.undo()
    assert load_checkpoint(path, spec=SPEC)[1] == {"n": 1}
    assert no_temp_files(tmp_path) == []


def test_save_checkpoint_verifies_the_members(tmp_path, monkeypatch):
    """A checkpoint whose re-read does not give the expected members is not renamed."""
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, good_state(), {"n": 1})
    real = ckpt_mod._npz  # the .npz is built there (one buffer), not by np.savez

    def drops_a_member(arrays):
        arrays.pop("top")
        return real(arrays)

    monkeypatch.setattr(ckpt_mod, "_npz", drops_a_member)
    with pytest.raises(WriteError, match="checkpoint.npz: it holds"):
        save_checkpoint(path, good_state(), {"n": 2})
    monkeypatch.undo()
    assert load_checkpoint(path, spec=SPEC)[1] == {"n": 1}


def test_concurrent_saves_do_not_collide_on_a_temp_name(tmp_path):
    """Two starts used the same ``.checkpoint.npz.tmp.npz``; now each has its own."""
    import threading
    path = tmp_path / "checkpoint.npz"
    errors = []

    def save(k):
        try:
            for _ in range(10):
                save_checkpoint(path, good_state(), {"k": k})
        except Exception as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=save, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    assert load_checkpoint(path, spec=SPEC)[1]["k"] in range(4)
    assert no_temp_files(tmp_path) == []


def test_silo_spec_refuses_a_top_that_would_index_outside_the_arrays(tmp_path):
    from fipy_granular import presets
    from fipy_granular.geometries.silo.model import Silo
    silo = Silo(presets.case_c(), 20.0, 12, 40.0, 10, initial="heap")
    spec = silo.state_spec()
    assert spec["top"] == ((12,), "i", 0, 10)
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, silo.state(), {"version": "x"})
    state, _ = load_checkpoint(path, spec=spec)
    silo.restore(state)  # a good one restores
    for bad in (10**9, -5):
        crafted = silo.state()
        crafted["top"] = crafted["top"].copy()
        crafted["top"][3] = bad
        save_checkpoint(path, crafted, {"version": "x"})
        with pytest.raises(CheckpointError, match=f"array 'top' holds {bad}"):
            load_checkpoint(path, spec=spec)
    other = Silo(presets.case_c(), 20.0, 20, 40.0, 10, initial="heap")
    with pytest.raises(CheckpointError, match=r"has shape \(12,\), expected \(20,\)"):
        load_checkpoint(path, spec=other.state_spec())


# --------------------------------------------------------------------------- output dirs
def test_new_directory_gets_the_marker_first_and_is_locked(tmp_path, monkeypatch):
    out = tmp_path / "run"
    written = []
    real = atomic_mod.atomic_write_bytes

    def spy(path, data, **k):
        written.append(Path(path).name)
        return real(path, data, **k)

    monkeypatch.setattr(outdir_mod, "atomic_write_text",
                        lambda p, t, keep="": spy(p, t.encode(), keep=keep))
    with OutputDirectory(out, "new") as od:
        assert od.locked and od.path == out
        assert written == [MARKER]
        assert sorted(os.listdir(out)) == sorted([MARKER, LOCK_NAME])
        marker = read_marker(out)
        assert marker["written_by"] == "fipy_granular" and marker["kind"] == "run"
        assert "version" in marker
        for mode in ("new", "overwrite", "resume"):  # a second run, an overwrite, a resume
            with pytest.raises(OutputError, match="is in use by another fipy-granular process"):
                with OutputDirectory(out, mode):
                    pass
        assert read_marker(out) is not None
    assert not od.locked
    json.loads((out / MARKER).read_text())


def test_new_on_an_own_directory_with_files_needs_overwrite(tmp_path):
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x = 1\n")
    with pytest.raises(OutputError) as exc:
        with OutputDirectory(out, "new"):
            pass
    assert "give --overwrite to replace it or --resume to continue it" in one_line(exc)
    assert (out / "config.toml").exists()
    with OutputDirectory(out, "resume"):
        assert (out / "config.toml").exists()


def test_empty_existing_directory_may_be_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    with OutputDirectory(out, "new"):
        pass
    assert read_marker(out) is not None


def test_overwrite_removes_only_the_package_files(tmp_path):
    """Files the package wrote (in its ledger) go; the user's stay, whatever their names."""
    out = tmp_path / "run"
    ours = ["config.toml", "checkpoint.npz", "metrics.json", "deposit.png", "anim.gif",
            "deposit_00000.vti", "deposit.pvd", "surface_00003.vtp", "surface.pvd",
            "deposit_00001.vtu"]
    # killed writes: mkstemp's names (8 characters) of an atomic write and of a picture
    temporary = [".checkpoint.npz.ab12_z9q.tmp", ".deposit.png.k3j2x8aa.tmp.png"]
    theirs = ["notes.txt", "analysis.py", "deposit_notes.md", "surface.csv",
              ".deposit.png.backup.tmp", ".config.toml.v1.tmp"]  # not the package's temporaries
    with OutputDirectory(out, "new"):
        for name in ours:
            atomic_write_text(out / name, "<VTKFile></VTKFile>")  # passes the VTK tail check
        for name in theirs + temporary:
            (out / name).write_text("x")
        (out / "keep.png.d").mkdir()
    with OutputDirectory(out, "overwrite") as od:
        left = set(os.listdir(out))
        assert left == set(theirs) | {MARKER, LOCK_NAME, LEDGER, "keep.png.d"}
        assert {p.name for p in od.removed} == set(ours + temporary)
    assert (out / LEDGER).read_text() == ""  # what it listed is gone


def test_a_directory_named_like_an_output_stops_overwrite_before_anything_goes(tmp_path):
    """A run would fail on it at the end (EISDIR): refused first, and never removed."""
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "checkpoint.npz", "x")
    (out / "metrics.json").mkdir()
    for mode in ("overwrite", "resume"):
        with pytest.raises(OutputError) as exc:
            with OutputDirectory(out, mode):
                pass
        assert "'metrics.json' named like its output, not written by" in one_line(exc)
    assert (out / "metrics.json").is_dir() and (out / "checkpoint.npz").exists()


def test_a_removed_ledger_does_not_make_the_users_files_the_packages(tmp_path):
    """Only a marker of a version before the ledger adopts; today's says it keeps one."""
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "checkpoint.npz", "x")
    assert read_marker(out)["ledger"] is True
    (out / LEDGER).unlink()
    (out / "notes.png").write_text("mine")
    with pytest.raises(OutputError) as exc:
        with OutputDirectory(out, "overwrite"):
            pass
    assert "'checkpoint.npz' and 1 more named like its output" in one_line(exc)
    assert (out / "notes.png").read_text() == "mine"


def test_a_lock_that_is_not_a_file_is_refused_in_one_line(tmp_path):
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "checkpoint.npz", "x")
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (out / LOCK_NAME).unlink()
    (out / LOCK_NAME).symlink_to(victim)
    with pytest.raises(OutputError) as exc:
        with OutputDirectory(out, "overwrite"):
            pass
    assert "is not a regular file (tampered with)" in one_line(exc)
    assert victim.read_text() == "keep" and (out / "checkpoint.npz").exists()


def test_a_users_file_named_like_an_output_stops_overwrite_and_resume(tmp_path):
    """A frame-like file the package did not write: refused before anything is touched."""
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "deposit_00000.vti", "<VTKFile></VTKFile>")
    (out / "deposit_99999.vti").write_text("the user's")
    (out / "deposit.png").write_text("the user's picture")
    before = {n: (out / n).read_bytes() for n in os.listdir(out) if n != LOCK_NAME}
    for mode in ("overwrite", "resume"):
        with pytest.raises(OutputError) as exc:
            with OutputDirectory(out, mode):
                pass
        text = one_line(exc)
        assert "'deposit.png' and 1 more named like its output, not written by fipy-granular" \
            in text and "move them away" in text
        assert {n: (out / n).read_bytes() for n in os.listdir(out) if n != LOCK_NAME} == before
    # and a write of the package's never replaces such a file, even inside a run
    with pytest.raises(OutputError) as exc:
        atomic_write_text(out / "deposit.png", "ours")
    assert "exists and was not written by fipy-granular" in one_line(exc)
    assert (out / "deposit.png").read_text() == "the user's picture"


@pytest.mark.parametrize("ledger, why", [
    ("../../etc/passwd\n", "is not a file name of this directory"),
    ("a\n\nb\n", "line 2 = '' is not a file name"),
    (".fipy-granular\n", "is not a file name of this directory"),
    (b"\xff\xfe\n", "not UTF-8 text"),
])
def test_a_crafted_ledger_is_refused_in_one_line(tmp_path, ledger, why):
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x")
    victim = tmp_path / "etc" / "passwd"
    victim.parent.mkdir()
    victim.write_text("root")
    (out / LEDGER).write_bytes(ledger if isinstance(ledger, bytes) else ledger.encode())
    with pytest.raises(OutputError) as exc:
        with OutputDirectory(out, "overwrite"):
            pass
    assert why in one_line(exc)
    assert victim.read_text() == "root" and (out / "config.toml").exists()


def test_a_listed_name_that_is_not_an_output_is_never_removed(tmp_path):
    """The ledger is untrusted: it can only narrow what an overwrite removes, never widen it."""
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x")
    (out / "thesis.tex").write_text("mine")
    with open(out / LEDGER, "a") as fh:
        fh.write("thesis.tex\n")
    with OutputDirectory(out, "overwrite") as od:
        assert {p.name for p in od.removed} == {"config.toml"}
    assert (out / "thesis.tex").read_text() == "mine"


def test_a_ledger_line_cut_by_a_kill_does_not_swallow_the_next_name(tmp_path):
    out = tmp_path / "run"
    with OutputDirectory(out, "new"):
        atomic_write_text(out / "config.toml", "x")
        with open(out / LEDGER, "a") as fh:
            fh.write("deposit_000")  # an append cut short
        atomic_write_text(out / "metrics.json", "{}")
    assert (out / LEDGER).read_text() == "config.toml\ndeposit_000\nmetrics.json\n"
    with OutputDirectory(out, "overwrite") as od:
        assert {p.name for p in od.removed} == {"config.toml", "metrics.json"}


def test_foreign_directory_is_refused_and_untouched(tmp_path, monkeypatch):
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("\\documentclass{article}")
    (out / "checkpoint.npz").write_text("theirs")  # even a file of our name is theirs here
    before = sorted(os.listdir(out))
    for mode in ("new", "overwrite", "resume"):
        with pytest.raises(OutputError) as exc:
            with OutputDirectory(out, mode):
                pass
        text = one_line(exc)
        assert "not a fipy-granular output directory" in text
        assert "choose another --output" in text
    assert "--overwrite cannot help" in text
    assert sorted(os.listdir(out)) == before  # no lock, no marker, nothing removed
    assert (out / "thesis.tex").read_text() == "\\documentclass{article}"
    monkeypatch.chdir(out)  # ``-o .`` in the user's working directory
    with pytest.raises(OutputError):
        with OutputDirectory(".", "overwrite"):
            pass
    assert sorted(os.listdir(out)) == before


def test_a_file_or_a_missing_resume_is_refused(tmp_path):
    (tmp_path / "results.txt").write_text("mine")
    with pytest.raises(OutputError, match="is a file"):
        with OutputDirectory(tmp_path / "results.txt", "overwrite"):
            pass
    assert (tmp_path / "results.txt").read_text() == "mine"
    with pytest.raises(OutputError, match="nothing to resume"):
        with OutputDirectory(tmp_path / "nope", "resume"):
            pass
    assert not (tmp_path / "nope").exists()
    (tmp_path / "bare").mkdir()  # empty: a run stopped before it wrote anything
    with pytest.raises(OutputError, match="is empty .*nothing to resume: run without --resume"):
        with OutputDirectory(tmp_path / "bare", "resume"):
            pass
    (tmp_path / "bare" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="not a fipy-granular output directory"):
        with OutputDirectory(tmp_path / "bare", "resume"):
            pass


def test_a_forged_or_huge_marker_does_not_make_a_directory_ours(tmp_path):
    out = tmp_path / "d"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    for text in ("not json", json.dumps({"written_by": "someone"}), json.dumps([1]),
                 json.dumps({"written_by": "fipy_granular", "pad": "x" * 10000})):
        (out / MARKER).write_text(text)
        with pytest.raises(OutputError, match="not a fipy-granular output directory"):
            with OutputDirectory(out, "overwrite"):
                pass
    assert (out / "thesis.tex").exists()


def test_sweep_overwrite_removes_marked_cases_only(tmp_path):
    out = tmp_path / "sweep"
    with OutputDirectory(out, "new", kind="sweep"):
        for name in ("summary.csv", "summary.nc", "sweep.json"):
            atomic_write_text(out / name, "x")
        (out / "report.md").write_text("x")
        with OutputDirectory(out / "cases" / "abc", "new"):
            atomic_write_text(out / "cases" / "abc" / "checkpoint.npz", "x")
        with OutputDirectory(out / "cases" / "mixed", "new"):
            atomic_write_text(out / "cases" / "mixed" / "metrics.json", "x")
            (out / "cases" / "mixed" / "my_notes.txt").write_text("x")
        (out / "cases" / "foreign").mkdir()
        (out / "cases" / "foreign" / "checkpoint.npz").write_text("x")
    with pytest.raises(OutputError, match="holds a fipy-granular 'sweep', not a run"):
        with OutputDirectory(out, "overwrite"):
            pass
    with OutputDirectory(out, "overwrite", kind="sweep"):
        assert set(os.listdir(out)) == {"report.md", "cases", MARKER, LOCK_NAME, LEDGER}
        assert set(os.listdir(out / "cases")) == {"mixed", "foreign"}
        assert "my_notes.txt" in os.listdir(out / "cases" / "mixed")
        assert not (out / "cases" / "mixed" / "metrics.json").exists()
        assert (out / "cases" / "foreign" / "checkpoint.npz").exists()
        assert read_marker(out)["kind"] == "sweep"


def test_read_only_filesystem_gives_write_error_not_a_traceback(tmp_path, monkeypatch):
    def erofs(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(outdir_mod.Path, "mkdir", erofs)
    with pytest.raises(WriteError, match="EROFS") as exc:
        with OutputDirectory(tmp_path / "new", "new"):
            pass
    one_line(exc)
    monkeypatch.undo()
    (tmp_path / "ro").mkdir()
    monkeypatch.setattr(atomic_mod.tempfile, "mkstemp", erofs)
    with pytest.raises(WriteError, match=r"\.fipy-granular: read-only file system \(EROFS\)"):
        with OutputDirectory(tmp_path / "ro", "new"):
            pass
    monkeypatch.undo()
    with OutputDirectory(tmp_path / "ro", "new"):  # the lock was released on the failure
        pass


def _hold_lock(path, ready, release):
    with OutputDirectory(path, "new"):
        atomic_write_text(Path(path, "checkpoint.npz"), "live")
        ready.set()
        release.wait(60)


def test_a_live_run_locks_its_directory_against_another_process(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    out = tmp_path / "run"
    ready, release = ctx.Event(), ctx.Event()
    child = ctx.Process(target=_hold_lock, args=(str(out), ready, release))
    child.start()
    try:
        assert ready.wait(120), "the child did not take the lock"
        for mode in ("new", "overwrite", "resume"):
            with pytest.raises(OutputError) as exc:
                with OutputDirectory(out, mode):
                    pass
            text = one_line(exc)
            if mode != "new":
                assert "in use by another fipy-granular process" in text
                assert "wait for it or choose another --output" in text
        assert (out / "checkpoint.npz").read_text() == "live"  # the overwrite removed nothing
        release.set()
        with OutputDirectory(out, "resume", wait=60):  # waits for the child to let go
            pass
    finally:
        release.set()
        child.join(60)
        if child.is_alive():
            child.terminate()
    assert child.exitcode == 0
    with OutputDirectory(out, "overwrite"):
        assert not (out / "checkpoint.npz").exists()
        assert (out / LOCK_NAME).exists()  # the lock file is never removed
