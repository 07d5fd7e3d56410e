"""A model's ``run(until, every)`` has the configs' limits (issue 18, leftovers of the last
session): ``until`` is the configs' ``run.duration`` range from the model's time (in
1/gamma of its mixture: the rule :data:`fipy_granular.config.base.DURATION`), ``every``
gives at most ``run.frames``' limit of frames.  ``run(until=1e12)`` ran (hours, and only a
Ctrl-C ended it), ``every=1e-9`` listed 1e10 frame times before the first step."""

import pytest

import fipy_granular as fg
from fipy_granular.config.base import LIMITS

# gamma = 2: 1/gamma = 0.5, so a check forgetting the units would pass 1e10 / 2 < until
MIX = fg.Mixture.canonical(35.0, 40.0, 38.0, 37.0, x0=0.4, gamma=2.0, v=3.0)
D = MIX.grain_size
BUILD = {"silo": lambda: fg.Silo(MIX, 30 * D, nx=30),
         "cylinder": lambda: fg.CylindricalSilo(MIX, 15 * D, nr=15),
         "drum": lambda: fg.Drum(MIX, 12 * D)}


@pytest.mark.parametrize("kind", sorted(BUILD))
def test_until_past_the_duration_limit_is_refused(kind):
    model = BUILD[kind]()
    limit = LIMITS["duration"] / MIX.gamma          # 5e9 in the model's time
    with pytest.raises(fg.ParameterError, match=r"^until = .*: the time from t = 0 must lie "
                       r"in \[5e-301, 5e\+09\], i\.e\. \[1e-300, 1e\+10\] 1/gamma"):
        model.run(until=limit * 1.01)
    assert model.t == 0.0 and model.steps == 0


@pytest.mark.parametrize("every,why", [(1e-9, r"1e\+09 frames from t = 0 to until = 1, "
                                                r"more than 10000"),
                                       (0.0, "must be > 0"), (True, "must be > 0"),
                                       ("0.1", "must be a number")])
def test_every_giving_too_many_frames_is_refused(every, why):
    model = BUILD["silo"]()
    with pytest.raises(fg.ParameterError, match=f"^every = .*{why}"):
        model.run(until=1.0, every=every)
    assert model.steps == 0


def test_until_is_a_number_and_the_limit_counts_from_the_model_time():
    model = BUILD["silo"]()
    with pytest.raises(fg.ParameterError, match=r"^until = '1': must be a number"):
        model.run(until="1")
    model.run(until=0.5, every=0.25)
    assert model.t == 0.5
    # the limit is on the time still to run: t + limit is allowed from t (checked, not run:
    # every makes the frame count the refusal)
    with pytest.raises(fg.ParameterError, match="^every = "):
        model.run(until=0.5 + LIMITS["duration"] / MIX.gamma, every=1e-3)


def test_an_output_name_too_long_is_one_line(tmp_path):
    """``run(output=...)`` with a name longer than the file system takes: an OutputError of
    one line (it was a bare OSError with the whole name), and nothing written."""
    model = BUILD["silo"]()
    with pytest.raises(fg.OutputError, match=r"^output '.*\(\d+ characters\): file name too "
                                             r"long \(ENAMETOOLONG\); nothing was written$"):
        model.run(until=0.1, output=tmp_path / ("x" * 300))
    assert list(tmp_path.iterdir()) == [] and model.steps == 0
