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
