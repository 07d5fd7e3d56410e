"""Configured runs: one TOML schema per geometry, for the command line and the Python API.

Units: lengths are in grain sizes ``d = v / gamma`` (eq. gamma), times in
``1 / gamma``, rates (``x0``, ``dx12``) in units of gamma and influxes in
``v d`` (so ``J = 1`` is a rolling layer one grain thick at the pour point),
or quantity strings with a ``[units]`` section (:mod:`.units`).  The geometry
section a config holds (``[silo]``, ``[cylinder]``, ``[drum]``...) names its
geometry (:func:`schema_of`); every function here dispatches on the registry
(:mod:`fipy_granular.geometries`): :func:`resolve` fills every default and
checks every value, :func:`estimate` says what a run costs before anything
is allocated, :func:`build` makes the model and the run plan.
"""

import hashlib
import json
import os
from pathlib import Path

from ..errors import ConfigError, quote
from ..geometries import DEFAULT, GEOMETRIES, config_schema, geometry, geometry_of
from . import units
from .physical import physical_values
from .base import check_type, name, suggest
from .files import read_toml
from .mixture import resolve_mixture

__all__ = ["resolve", "load", "estimate", "build", "to_toml", "config_hash", "example_toml",
           "schema_of"]


def load(path):
    """Read a TOML config file and :func:`resolve` it (paths relative to the file's folder)."""
    raw = read_toml(path)
    return resolve(raw, base_dir=Path(os.fspath(path)).parent)


def schema_of(raw):
    """The geometry a config describes and its schema: the geometry section it holds.

    The default geometry (the 2-D silo) when no geometry section is given;
    giving two of them is an error unless the registry accepts the pair
    (:func:`~fipy_granular.geometries.config_schema`).
    """
    return config_schema(raw)


def resolve(raw=None, base_dir=None):
    """Every key filled and checked; raises :class:`ConfigError` naming the bad key.

    ``base_dir`` is the folder a path (a floor file) is taken relative to
    (:func:`load` passes the config file's folder; default the current
    directory).  Sizes, the time-step count and the memory are estimated and
    capped before any array is allocated (:func:`estimate`).
    """
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise ConfigError(f"config = {quote(raw)}: must be a table of sections")
    raw, record = units.to_grain_units(raw)  # quantities ("30 cm") -> grain units
    try:
        out = _resolve_grain_units(raw, base_dir)
    except ConfigError as exc:
        raise ConfigError(units.describe_error(record, str(exc))) from None
    if units.has_units(record):
        _, schema = schema_of(out)
        flows = [e for keys in schema.values() for e in keys.values() if e[3:4] == ("flow2d",)]
        if record.get("gap") is not None and not flows:
            raise ConfigError(f"units.gap = {quote(record['units'].get('gap'))}: only the "
                              "2-D flows of a cell (area per time) use a gap; this config has "
                              "none, so it would be ignored")
        out["units"] = units.units_section(record)
    elif out.get("run", {}).get("coordinates") == "physical":
        raise ConfigError("run.coordinates = 'physical': needs [units] grain_size (this "
                          "config is in grain units, and so are its series)")
    return out


def _other_section_key(kind, section, key):
    """Another geometry whose ``[section]`` has ``key`` (for the message), or None."""
    for other in GEOMETRIES:
        if other != kind and key in geometry(other).schema.get(section, {}):
            return other
    return None


def _resolve_grain_units(raw, base_dir):
    kind, schema = schema_of(raw)
    known = set(GEOMETRIES).union(*(geometry(g).schema for g in GEOMETRIES))
    for section in raw:
        if section not in schema:
            if section in known:
                raise ConfigError(f"[{name(section)}]: not a section of a {kind} config "
                                  f"(known: {', '.join(schema)})")
            raise ConfigError(f"[{name(section)}]: unknown section{suggest(section, known)}; "
                              f"known: {', '.join(schema)}")
        if not isinstance(raw[section], dict):
            raise ConfigError(f"[{section}] = {quote(raw[section])}: must be a table of keys")
    out = {}
    optional = geometry(kind).optional_sections
    for section, keys in schema.items():
        if section in optional and section not in raw:
            continue  # an optional section left out: its default, and no trace in the hash
        given = raw.get(section, {})
        for key in given:
            if key not in keys:
                other = _other_section_key(kind, section, key)
                if other is not None and section != "run":
                    raise ConfigError(f"{section}.{name(key)}: only a {other} config's "
                                      f"[{section}] has it (this [{section}] has: "
                                      f"{', '.join(keys)})")
                raise ConfigError(f"{section}.{name(key)}: unknown key{suggest(key, keys)}")
        out[section] = {}
        for key, entry in keys.items():
            value = given.get(key, entry[1])
            out[section][key] = None if value is None else check_type(f"{section}.{key}",
                                                                      value, entry[0])
    resolve_mixture(out)
    geometry(kind).resolve(out, base_dir)
    return out


def estimate(cfg):
    """Resources of a resolved config, before anything is allocated (any geometry)."""
    return geometry_of(cfg).estimate(cfg)


def build(cfg):
    """The model of a resolved config and its plan (``until``, ``grain_size``, ``gamma``)."""
    return geometry_of(cfg).build(cfg)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _lab_value(value):
    """A physical value of a comment: ``2``, or ``[0, 1.5, 3]`` for a list key (feed.times)."""
    if isinstance(value, list):
        return "[" + ", ".join(f"{x:.6g}" for x in value) + "]"
    return f"{value:.6g}"


def to_toml(cfg, comments=True, derived=()):
    """A resolved config as TOML text (units as comments; the ``"section.key"`` names in
    ``derived`` written as comments: values the config derives when they are left out).

    A config that used physical units keeps its ``[units]`` table (the exact
    scales), its values in grain units, and, in comments, the same values in
    SI units: both forms, and reading it back gives the same run.
    """
    lines = []
    physical = {}
    if "units" in cfg:
        record = units.record_of(cfg)
        physical = physical_values(record, cfg, lists=True)  # feed.times ... too
        if comments:
            lines += units.annotate(record) + [""]
    _, schema = schema_of(cfg)
    for section, keys in schema.items():
        if section not in cfg:  # an optional section left out
            if comments:
                lines.append(f"# [{section}]  (optional)")
                lines += [f"# {key} =   # {entry[2]}" for key, entry in keys.items()] + [""]
            continue
        lines.append(f"[{section}]")
        for key, entry in keys.items():
            help_text = entry[2]
            value = cfg[section].get(key)
            if value is None:
                if comments:
                    lines.append(f"# {key} =   # {help_text}")
                continue
            phys = physical.get(f"{section}.{key}")
            lab = f" (= {_lab_value(phys['value'])} {phys['unit']})" if phys else ""
            tail = f"  # {help_text}{lab}" if comments else ""
            mark = "# " if f"{section}.{key}" in derived else ""
            lines.append(f"{mark}{key} = {_toml_value(value)}{tail}")
        lines.append("")
    if "units" in cfg:
        lines.append("[units]  # the physical scales (SI), exactly")
        lines += [f"{k} = {_toml_value(v)}" for k, v in cfg["units"].items()] + [""]
    return "\n".join(lines)


def config_hash(cfg):
    """A short, stable id of a resolved config (the physics and the schedule)."""
    text = json.dumps(cfg, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def example_toml(kind=DEFAULT):
    """An annotated example config of a geometry (its default, every key shown)."""
    if kind not in GEOMETRIES:
        raise ConfigError(f"kind = {quote(kind)}: one of {', '.join(GEOMETRIES)}")
    cfg = resolve({} if kind == DEFAULT else {kind: {}})
    head = ("# fipy_granular run configuration (TOML).\n"
            "# Lengths in grain sizes d = v/gamma, times in 1/gamma, rates in units of gamma,\n"
            "# influxes in v d.  Keys left out take the defaults shown here; the [mixture]\n"
            "# keys default to the preset's values.  `fipy-granular presets` lists presets.\n\n")
    # the keys the config derives (the grid from the width...): shown, commented, so that an
    # edited length still gets its own grid
    _, schema = schema_of(cfg)
    derived = {f"{sec}.{key}" for sec, keys in schema.items() if sec in cfg
               for key, entry in keys.items()
               if entry[1] is None and cfg[sec].get(key) is not None}
    return head + to_toml(cfg, derived=derived)
