"""The Python API's true/false arguments and numpy scalars (issue 18, the last probe).

``fg.Silo(small_angle="no")`` was taken as True (``bool("no")``), and ``numpy.True_`` was
taken as a length of 1 (``float(numpy.True_) == 1.0``; it is no subclass of ``bool``).  A
config's ``small_angle = "no"`` is refused; the API now refuses it by the same kind of
rule (:func:`fipy_granular.errors.check_flag`).  The steady profile's ``points`` has the
CLI's range (``--points``: one rule, :func:`fipy_granular.physics.steady.check_points`).
Constructions only."""

import subprocess
import sys

import numpy as np
import pytest

import fipy_granular as fg
from fipy_granular.errors import ParameterError, check_count, check_finite, check_flag
from fipy_granular.physics.feed import Table

MIX = fg.presets.get("case-b")
D = MIX.grain_size


@pytest.mark.parametrize("value", ["no", "false", 0, 1, 1.0, None, [True]])
def test_check_flag_takes_only_booleans(value):
    with pytest.raises(ParameterError, match=r"^k = .*: must be True or False$"):
        check_flag("k", value)


def test_numpy_booleans_are_flags_not_numbers():
    assert check_flag("k", np.True_) is True and check_flag("k", np.bool_(False)) is False
    with pytest.raises(ParameterError, match="must be a number"):
        check_finite("length", np.True_)
    with pytest.raises(ParameterError, match="must be an integer"):
        check_count("nx", np.False_, 0)
    # numpy numbers stay numbers
    assert check_finite("length", np.float32(2.5)) == 2.5 and check_count("nx", np.int64(7), 1) == 7


@pytest.mark.parametrize("build", [
    lambda v: fg.Silo(MIX, 60 * D, small_angle=v),
    lambda v: fg.CylindricalSilo(MIX, 30 * D, small_angle=v),
    lambda v: fg.Drum(MIX, 20 * D, advect_store=v),
    lambda v: fg.steady_fill(MIX, 60 * D, 0.5, exact=v),
    lambda v: fg.steady_fill_cylindrical(MIX, 30 * D, 0.5, exact=v),
    lambda v: Table([0.0, 1.0], [0.3, 0.2], [0.2, 0.3], repeat=v),
], ids=["silo", "cylinder", "drum", "steady", "steady-cylindrical", "feed-table"])
def test_a_string_is_not_a_flag(build):
    with pytest.raises(ParameterError, match=r"= 'no': must be True or False"):
        build("no")


def test_a_numpy_flag_is_the_flag():
    a = fg.Silo(MIX, 60 * D, small_angle=np.True_)
    assert a.small_angle is True
    prof = fg.steady_fill(MIX, 60 * D, 0.5, exact=np.False_, points=20)
    ref = fg.steady_fill(MIX, 60 * D, 0.5, exact=False, points=20)
    np.testing.assert_array_equal(prof.R1, ref.R1)


def test_a_numpy_boolean_is_no_length():
    with pytest.raises(ParameterError, match=r"^length = np\.True_: must be a number"):
        fg.Silo(MIX, np.True_)


@pytest.mark.parametrize("points,why", [(0, "must be an integer >= 1"), (2.5, "integer"),
                                        ("200", "integer"),
                                        (10**6 + 1, r"must lie in \[1, 1000000\]")])
@pytest.mark.parametrize("steady", [fg.steady_fill, fg.steady_fill_cylindrical])
def test_steady_points_have_the_cli_range(steady, points, why):
    with pytest.raises(ParameterError, match=f"points = .*{why}"):
        steady(MIX, 60 * D, 0.5, points=points)


@pytest.mark.parametrize("points,why", [("0", "must be an integer >= 1"),
                                        ("1000001", r"must lie in \[1, 1000000\]")])
def test_cli_steady_points_one_line(points, why):
    res = subprocess.run([sys.executable, "-m", "fipy_granular", "steady", "--points", points],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and f"--points = {points}" in lines[0], lines
    assert __import__("re").search(why, lines[0])
