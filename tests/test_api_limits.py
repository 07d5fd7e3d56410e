"""The Python API refuses what the configs refuse, by the same rule (issue 18, "What a new
user's trial found": one validation for both entry points).

A stranger's probe built ``Silo(mix, length=0.5 d)``, ``length=1e7 d``, ``feed=(1e9, 1e9)``,
``surface_layer=5000 d``, ``Drum(radius=1e6 d)``... which the configs refuse.  Each range
is now one :class:`fipy_granular.config.base.Range` (the drum's in
``geometries/drum/sizes.py``) that a config's resolver and a model's constructor both
call: the config names its dotted key (ConfigError), the constructor its argument
(ParameterError), in the mixture's units, the range said in both the mixture's units and
the config's (grain sizes d, v d, v d^2, gamma).  The mixture here has ``gamma = 2``,
``v = 3`` (``d = 1.5``, ``v d = 4.5``, ``v d^2 = 6.75``), so a check forgetting the units
would be caught.  Constructions only, no runs.
"""

import re

import pytest

import fipy_granular as fg
from fipy_granular.config import base
from fipy_granular.config.api import build, resolve
from fipy_granular.errors import ConfigError, ParameterError
from fipy_granular.geometries.drum import sizes as drum_sizes

MIX = fg.Mixture.canonical(35.0, 40.0, 38.0, 37.0, x0=0.4, gamma=2.0, v=3.0)
D = MIX.grain_size                  # 1.5
VD = MIX.v * D                      # 4.5
VD2 = MIX.v * D * D                 # 6.75
G = MIX.gamma                       # 2
RUN = {"frames": 2, "vtk": False, "pictures": False}


def merged(*parts):
    out = {}
    for part in parts:
        for section, keys in part.items():
            out.setdefault(section, {}).update(keys)
    return out


# --------------------------------------------------------------------------- the cases
# config(value): a raw config; api(value): the constructor's call; ``value`` in the
# config's units (the API's is value times the mixture's unit)
def configured(base_raw):
    """``cfg(key, **sections)``: ``make(value)``, the raw config ``base_raw`` with
    ``sections`` merged in and ``value`` at the dotted ``key``."""
    def cfg(key, **sections):
        section, field = key.split(".")

        def make(value):
            return merged(base_raw, sections, {section: {field: value}})
        return make
    return cfg


silo_cfg = configured({"run": {**RUN, "duration": 1.0}, "silo": {"length": 10.0, "nx": 20}})
cyl_cfg = configured({"run": {**RUN, "duration": 1e-3},
                      "cylinder": {"radius": 10.0, "nr": 20}})
drum_cfg = configured({"run": {**RUN, "rotations": 1.0},
                       "drum": {"radius": 10.0, "omega": 0.002}})


def silo_api(value_to_kwargs):
    def call(value):
        kwargs = dict(length=10 * D, nx=20, height=20 * D, ny=40)
        kwargs.update(value_to_kwargs(value))
        return fg.Silo(MIX, **kwargs)
    return call


def cyl_api(value_to_kwargs):
    def call(value):
        kwargs = dict(radius=10 * D, nr=20, height=20 * D, nz=40)
        kwargs.update(value_to_kwargs(value))
        return fg.CylindricalSilo(MIX, **kwargs)
    return call


def drum_api(value_to_kwargs):
    def call(value):
        kwargs = dict(radius=10 * D, omega=0.002 * G)
        kwargs.update(value_to_kwargs(value))
        return fg.Drum(MIX, **kwargs)
    return call


#: (id, key, argument, config, api, inside, outside): values in the config's units, just
#: inside and just outside one limit (an open bound: the bound itself is outside)
CASES = [
    ("silo-length-low", "silo.length", "length", silo_cfg("silo.length", silo={"nx": 3}),
     silo_api(lambda v: dict(length=v * D, nx=3)), 1.0, 0.999),
    ("silo-length-high", "silo.length", "length",
     silo_cfg("silo.length", silo={"nx": 3, "ny": 2}),
     silo_api(lambda v: dict(length=v * D, nx=3, ny=2)), 1e6, 1.001e6),
    ("silo-height", "silo.height", "height", silo_cfg("silo.height", silo={"ny": 2}),
     silo_api(lambda v: dict(height=v * D, ny=2)), 1e7, 1.001e7),
    ("silo-surface_layer", "silo.surface_layer", "surface_layer",
     silo_cfg("silo.surface_layer"), silo_api(lambda v: dict(surface_layer=v * D)), 1000.0,
     1000.5),
    ("silo-J1", "feed.J1", "feed J1", silo_cfg("feed.J1", feed={"J2": 0.0}),
     silo_api(lambda v: dict(feed=(v * VD, 0.0))), 1000.0, 1000.5),
    ("silo-J2", "feed.J2", "feed J2", silo_cfg("feed.J2", feed={"J1": 0.5}),
     silo_api(lambda v: dict(feed=(0.5 * VD, v * VD))), 1000.0, 1e9),
    ("silo-min-feed", "feed.J1", "feed", silo_cfg("feed.J1", feed={"J2": 0.0}),
     silo_api(lambda v: dict(feed=(v * VD, 0.0))), 1e-6, 0.99e-6),
    ("cylinder-radius-low", "cylinder.radius", "radius",
     cyl_cfg("cylinder.radius", cylinder={"nr": 3, "spout_radius": 0.4}),
     cyl_api(lambda v: dict(radius=v * D, nr=3, spout_radius=0.4 * D)), 1.0, 0.999),
    ("cylinder-radius-high", "cylinder.radius", "radius",
     cyl_cfg("cylinder.radius", cylinder={"nr": 3, "nz": 2}),
     cyl_api(lambda v: dict(radius=v * D, nr=3, nz=2)), 1e6, 1.001e6),
    ("cylinder-height", "cylinder.height", "height",
     cyl_cfg("cylinder.height", cylinder={"nz": 2}),
     cyl_api(lambda v: dict(height=v * D, nz=2)), 1e7, 1.001e7),
    ("cylinder-surface_layer", "cylinder.surface_layer", "surface_layer",
     cyl_cfg("cylinder.surface_layer"), cyl_api(lambda v: dict(surface_layer=v * D)), 1000.0,
     1000.5),
    ("cylinder-Q1", "feed.Q1", "feed Q1", cyl_cfg("feed.Q1", feed={"Q2": 0.0}),
     cyl_api(lambda v: dict(feed=(v * VD2, 0.0))), 1e9, 1.001e9),
    ("cylinder-min-feed", "feed.Q1", "feed", cyl_cfg("feed.Q1", feed={"Q2": 0.0}),
     cyl_api(lambda v: dict(feed=(v * VD2, 0.0))), 1e-6, 0.99e-6),
    ("drum-radius-low", "drum.radius", "radius", drum_cfg("drum.radius"),
     drum_api(lambda v: dict(radius=v * D)), 4.01, 4.0),
    ("drum-radius-high", "drum.radius", "radius",
     drum_cfg("drum.radius", drum={"n": 8, "omega": 1e-5}),
     drum_api(lambda v: dict(radius=v * D, n=8, omega=1e-5 * G)), 1e4, 1.001e4),
    # past 1 gamma only the thick law's bound (Omega <= shear / 16) lets omega through
    ("drum-omega", "drum.omega", "omega",
     drum_cfg("drum.omega", flow={"law": "thick", "shear_rate": 100.0}),
     drum_api(lambda v: dict(omega=v * G, law="thick", shear_rate=100.0 * G)), 1.0, 1.2),
    ("drum-surface_layer", "drum.surface_layer", "surface_layer", drum_cfg("drum.surface_layer"),
     drum_api(lambda v: dict(surface_layer=v * D)), 1000.0, 1000.5),
]


def _config_verdict(raw):
    try:
        resolve(raw)
    except ConfigError as exc:
        return str(exc)
    return None


def _api_verdict(call):
    try:
        call()
    except ParameterError as exc:
        return str(exc)
    return None


def _interval(message):
    """The range a message states (``[1, 1e+06]``, ``(0, 1000]``, ``>= 1e-06``), in the
    config's units: a config's first, the API's after its "i.e."."""
    text = message.split("i.e. ", 1)[1] if "i.e. " in message else message.split(": ", 1)[1]
    found = re.search(r"[\[(][^\]]*\]|>=? \S+", text)
    return found.group(0) if found else None


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_one_rule_inside_accepted_outside_refused_by_both(case):
    """Just inside: both the config and the constructor accept (the constructor in the
    mixture's units).  Just outside: the config names its dotted key, the constructor its
    argument, and both state the same range (the constructor's in the config's units after
    "i.e.", with the mixture's unit)."""
    _, key, arg, config, api, inside, outside = case
    assert _config_verdict(config(inside)) is None
    assert _api_verdict(lambda: api(inside)) is None
    refused = _config_verdict(config(outside))
    assert refused is not None and refused.startswith(f"{key} = "), refused
    message = _api_verdict(lambda: api(outside))
    assert message is not None, f"the API accepted {arg} = {outside!r} (config units)"
    assert message.startswith(f"{arg} = ") and "\n" not in message, message
    assert _interval(message) == _interval(refused) is not None, (message, refused)


def test_the_api_message_says_the_range_in_the_mixtures_units_and_the_configs():
    """``length = 0.75`` of grains of d = 1.5: the range is [1.5, 1.5e+06] of the mixture's
    lengths, [1, 1e+06] grain sizes; the feed's in v d = 4.5."""
    with pytest.raises(ParameterError) as exc:
        fg.Silo(MIX, length=0.5 * D, height=10.0, ny=20)
    assert str(exc.value) == ("length = 0.75: must lie in [1.5, 1.5e+06], i.e. [1, 1e+06] d "
                              "with d = 1.5 (a silo of less than a grain is none)")
    with pytest.raises(ParameterError) as exc:
        fg.Silo(MIX, length=10 * D, height=20 * D, ny=40, feed=(1e9, 1e9))
    assert str(exc.value) == ("feed J1 = 1000000000.0: must lie in [0, 4500], i.e. [0, 1000] "
                              "v d with v d = 4.5")
    with pytest.raises(ConfigError) as exc:
        resolve({"silo": {"length": 0.5}})
    assert str(exc.value) == ("silo.length = 0.5: must lie in [1, 1e+06] grain sizes (a silo "
                              "of less than a grain is none)")


@pytest.mark.parametrize("kind,rows", [("square", None), ("sine", None), ("table", "J1s")])
def test_a_schedules_influxes_have_the_constant_feeds_cap(kind, rows):
    """The config caps J1, J2 of a square or sine feed and each row of a table at
    LIMITS['influx'] v d; a schedule given to the constructor is held to the same."""
    from fipy_granular.physics import feed
    cap = base.LIMITS["influx"]
    if kind == "table":
        schedules = {"inside": feed.Table([0.0, 1.0], [cap * VD, 0.0], [0.0, 0.0]),
                     "outside": feed.Table([0.0, 1.0], [0.0, 1.001 * cap * VD], [0.5, 0.0])}
        raw = {"feed": {"kind": "table", "times": [0.0, 1.0], "J1s": [0.0, 1.001 * cap],
                        "J2s": [0.5, 0.0]}}
    else:
        cls = feed.Square if kind == "square" else feed.Sine
        extra = {} if kind == "square" else {"amplitude": 0.5}
        schedules = {where: cls(J * VD, 0.0, 4.0 / G, **extra)
                     for where, J in (("inside", cap), ("outside", 1.001 * cap))}
        raw = {"feed": {"kind": kind, "J1": 1.001 * cap, "J2": 0.0, "period": 4.0, **extra}}
    name = f"{rows}[1]" if rows else "J1"
    fg.Silo(MIX, 10 * D, 20, 20 * D, 40, feed=schedules["inside"])
    with pytest.raises(ParameterError, match=rf"^feed {re.escape(name)} = .*: must lie in "
                                             r"\[0, 4500\], i\.e\. \[0, 1000\] v d with"):
        fg.Silo(MIX, 10 * D, 20, 20 * D, 40, feed=schedules["outside"])
    refused = _config_verdict(merged({"run": {**RUN, "duration": 1.0}}, raw))
    assert refused.startswith(f"feed.{name} = ") and "must lie in [0, 1000] v d" in refused, \
        refused


# ------------------------------------------------ cell counts: one rule, edge moved for a test
# The configs cap each of nx, ny (nr, nz) at LIMITS['cells_1d'] = 1e7 and the drum's n at
# 1e6; a model of that size takes gigabytes to build, so the edge is checked on a copy of
# the one rule moved to a small value (both entry points follow it), and the real cap by a
# value past it (refused before anything is allocated).
CELLS_1D = base.LIMITS["cells_1d"]
#: (key, argument, the rule's module and name, its range, config, api)
CELL_CASES = [
    ("silo.nx", "nx", (base, "SLOPE_CELLS"), (3, CELLS_1D), silo_cfg("silo.nx"),
     silo_api(lambda v: dict(nx=v))),
    ("silo.ny", "ny", (base, "ROWS"), (1, CELLS_1D), silo_cfg("silo.ny"),
     silo_api(lambda v: dict(ny=v))),
    ("cylinder.nr", "nr", (base, "SLOPE_CELLS"), (3, CELLS_1D), cyl_cfg("cylinder.nr"),
     cyl_api(lambda v: dict(nr=v))),
    ("cylinder.nz", "nz", (base, "ROWS"), (1, CELLS_1D), cyl_cfg("cylinder.nz"),
     cyl_api(lambda v: dict(nz=v))),
    ("drum.n", "n", (drum_sizes, "CELLS"), (8, 10**6), drum_cfg("drum.n"),
     drum_api(lambda v: dict(n=v))),
]


@pytest.mark.parametrize("case", CELL_CASES, ids=[c[0] for c in CELL_CASES])
def test_cell_counts_past_the_cap_refused_by_both(case):
    key, arg, _, (low, high), config, api = case
    past = high + 1
    assert _config_verdict(config(past)) == f"{key} = {past}: must lie in [{low}, {high}]"
    assert _api_verdict(lambda: api(past)) == f"{arg} = {past}: must lie in [{low}, {high}]"


@pytest.mark.parametrize("case", CELL_CASES, ids=[c[0] for c in CELL_CASES])
def test_cell_counts_follow_the_one_rule_at_its_edge(case, monkeypatch):
    key, arg, (module, rule), _, config, api = case
    edge = 48
    monkeypatch.setattr(getattr(module, rule), "high", edge)
    assert _config_verdict(config(edge)) is None
    assert _api_verdict(lambda: api(edge)) is None
    assert _config_verdict(config(edge + 1)).startswith(f"{key} = {edge + 1}: must lie in")
    assert _api_verdict(lambda: api(edge + 1)).startswith(f"{arg} = {edge + 1}: must lie in")


# ------------------------------------------------------------------------- the drum's run
def test_the_drums_rotations_have_the_configs_cap(monkeypatch):
    """``run.rotations`` lies in (0, 1e5]; ``Drum.run(rotations=...)`` ran any number (the
    controller is replaced: nothing is stepped)."""
    import fipy_granular.run.drive as drive
    ends = []
    monkeypatch.setattr(drive, "run_to", lambda model, until, *a: ends.append(until))
    drum = fg.Drum(MIX, 10 * D, omega=0.002 * G)
    drum.run(rotations=1e5)
    assert ends == [pytest.approx(1e5 * 2 * 3.141592653589793 / (0.002 * G), rel=1e-12)]
    with pytest.raises(ParameterError, match=r"^rotations = 100001\.0: must lie in "
                                             r"\(0, 100000\]$"):
        drum.run(rotations=1e5 + 1)
    assert len(ends) == 1
    cap = merged({"run": {**RUN, "rotations": 1e5}}, {"drum": {"radius": 4.5, "omega": 0.1,
                                                               "n": 8}})
    assert _config_verdict(cap) is None
    cap["run"]["rotations"] = 1e5 + 1
    assert _config_verdict(cap) == "run.rotations = 100001.0: must lie in (0, 100000]"


# ------------------------------------------------ a config at an edge builds its model
@pytest.mark.parametrize("raw", [
    {"silo": {"length": 10.0, "nx": 20, "surface_layer": 1000.0},
     "feed": {"J1": 1000.0, "J2": 0.0}, "run": {"duration": 0.01}},
    {"cylinder": {"radius": 10.0, "nr": 20, "surface_layer": 1000.0},
     "feed": {"Q1": 1e9, "Q2": 0.0}, "run": {"duration": 1e-6}},
    {"drum": {"radius": 1e4, "n": 8, "omega": 1e-5, "surface_layer": 1000.0},
     "run": {"rotations": 1.0}},
], ids=["silo", "cylinder", "drum"])
def test_a_config_at_its_limits_builds_in_any_units(raw):
    """The config checks grain units, the model the mixture's (the value times d, v d...
    and divided again, rounded to 12 digits): a config at its edges, with a mixture whose
    d = 0.7 / 3 and v d are not round, is accepted by the model it builds."""
    cfg = resolve(merged({"run": RUN, "mixture": {"gamma": 3.0, "v": 0.7}}, raw))
    model, _ = build(cfg)
    d = 0.7 / 3.0
    assert model.surface_layer == pytest.approx(1000.0 * d, rel=1e-15)
