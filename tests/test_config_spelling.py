"""A config's values appear in its messages as TOML spells them (a stranger's probe:
``rise = true`` was echoed as ``run.rise = True``)."""

import pytest

from fipy_granular.config.api import resolve
from fipy_granular.config.base import shown
from fipy_granular.errors import ConfigError


@pytest.mark.parametrize("run, text", [
    ({"rise": True}, "run.rise = true: must be a number"),
    ({"frames": False}, "run.frames = false: must be an integer"),
    ({"vtk": 1}, "run.vtk = 1: must be true or false"),
])
def test_a_wrong_value_is_shown_as_the_config_wrote_it(run, text):
    with pytest.raises(ConfigError) as exc:
        resolve({"run": run})
    assert str(exc.value) == text


def test_shown_spells_booleans_the_toml_way_and_quotes_the_rest():
    assert shown(True) == "true" and shown([1, False]) == "[1, false]"
    assert shown("a") == "'a'" and shown(2.5) == "2.5" and shown([1, 2]) == "[1, 2]"
    assert len(shown("x" * 10**6)) < 200  # still one short line


def test_a_resume_with_another_config_names_what_differs(tmp_path):
    """``run CONFIG --resume DIR`` with a config other than DIR's: the keys that differ and
    both values, not only 'a different config' (a stranger's probe)."""
    from fipy_granular.errors import CheckpointError
    from fipy_granular.run.job import run_job
    raw = {"silo": {"length": 20.0}, "run": {"rise": 2.0, "frames": 2, "pictures": False,
                                             "vtk": False}}
    run_job(resolve(raw), output=tmp_path / "out", quiet=True)
    other = resolve({**raw, "silo": {"length": 22.0}})
    with pytest.raises(CheckpointError) as exc:
        run_job(other, output=tmp_path / "out", resume=True, quiet=True)
    text = str(exc.value)
    assert "silo.length = 20.0 in the run, 22.0 given" in text
    assert "silo.nx = 40 in the run, 44 given" in text and "more" in text


def test_a_resume_of_another_kind_of_run_says_so_and_unset_keys_are_not_differences(
        tmp_path):
    """A cylinder config against a silo run: one clause naming both kinds (it listed
    sections as Python dicts, a 391-character line); a square feed against a constant one
    names the keys set on one side as 'unset' on the other, and keys unset on both sides
    are no difference."""
    from fipy_granular.errors import CheckpointError
    from fipy_granular.run.job import run_job
    run = {"rise": 2.0, "frames": 2, "pictures": False, "vtk": False}
    run_job(resolve({"silo": {"length": 20.0}, "run": run}), output=tmp_path / "out",
            quiet=True)
    for raw, text in (
            ({"cylinder": {"radius": 20.0}, "run": run},
             "that directory holds a silo run, the config given is a cylinder"),
            ({"silo": {"length": 20.0}, "feed": {"kind": "square", "period": 10.0,
                                                 "low": 0.1}, "run": run},
             "feed.kind = 'constant' in the run, 'square' given; feed.low = unset in the "
             "run, 0.1 given; feed.period = unset in the run, 10.0 given)")):
        with pytest.raises(CheckpointError) as exc:
            run_job(resolve(raw), output=tmp_path / "out", resume=True, quiet=True)
        assert text in str(exc.value) and len(str(exc.value)) - len(str(tmp_path)) < 300
