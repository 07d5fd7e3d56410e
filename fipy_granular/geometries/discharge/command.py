"""The discharge's own subcommand: ``fipy-granular discharge RUN -o OUT``.

A light module (no numerics): the command line reads it to build its parser
(:func:`fipy_granular.geometries.commands`), then runs the config
:func:`config_of` gives through the same job as ``fipy-granular run`` (or, with
``--dry-run``, prints that job's estimate: :func:`fipy_granular.run.report.dry_run`).
"""

from pathlib import Path

__all__ = ["NAME", "add_parser", "config_of"]

#: the subcommand
NAME = "discharge"
#: ``init --kind discharge`` cannot write an example: a discharge needs a finished fill
EXAMPLE = False
#: the options that set a [discharge] key: option (its dest) -> key
OPTIONS = {"outlet_width": "outlet_width", "outlet_radius": "outlet_radius",
           "kinematic_b": "kinematic_b", "rate": "rate"}


def add_parser(sub):
    """Add the subcommand to the command line's subparsers ``sub``."""
    e = sub.add_parser(NAME, help="empty a finished 2-D fill through an outlet in its "
                                         "floor (the composition at the outlet)",
                       description="Discharge the deposit of a finished 2-D fill (RUN, its "
                                   "output directory; nothing is written there), or of a "
                                   "cylinder, through an outlet in its flat floor: the "
                                   "kinematic model's bulk flow at Beverloo's rate, into OUT.")
    e.add_argument("fill", metavar="RUN", help="the output directory of a finished fill")
    e.add_argument("--output", "-o", required=True, metavar="OUT",
                   help="output directory of the discharge")
    e.add_argument("--outlet-width", type=float, default=None, metavar="W",
                   help="outlet width D (grain sizes; default 10)")
    e.add_argument("--outlet-radius", type=float, default=None, metavar="R0",
                   help="a cylinder's outlet radius, on its axis (grain sizes; default "
                        "outlet width / 2)")
    e.add_argument("--kinematic-b", type=float, default=None, metavar="B",
                   help="B of the kinematic model (grain sizes; default 2)")
    e.add_argument("--rate", type=float, default=None, metavar="Q",
                   help="discharge rate (v d; default Beverloo's law)")
    e.add_argument("--no-surface-flow", action="store_true",
                   help="let a steep free surface slide, keeping its composition, instead of "
                        "rolling down it with the fill's surface flow (no segregation)")
    e.add_argument("--coordinates", default=None, metavar="{grains,physical}",
                   help="the points of the ParaView series: 'grains' (grain sizes d) or "
                        "'physical' (metres: the fill's [units] grain size times d); the "
                        "arrays and times stay in grain units (default: the fill's "
                        "run.coordinates)")
    e.add_argument("--resume", action="store_true", help="continue the discharge in OUT")
    e.add_argument("--overwrite", action="store_true",
                   help="replace an earlier discharge (or run) of the package in OUT")
    e.add_argument("--dry-run", action="store_true",
                   help="print what the discharge would cost (cells, steps, memory, disk, "
                        "time) and stop; nothing is written, not even OUT")
    e.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    return e


def config_of(args):
    """``(raw config, output directory, the command that resumes it)`` of the parsed ``args``.

    A discharge never writes into the fill's directory: an OUT inside RUN is a
    ValueError (one line, exit status 2).  A ``--resume`` without options of a
    discharge of RUN (the command its interruption prints) gives no config
    (None): OUT's own, with the options it was started with and its copy of its
    fill (``fill.npz``), is resumed, whether RUN is still there or not.  With
    options it reads RUN again, and a fill changed since the discharge began
    is named as such (``discharge.fill_state``); a ``--resume`` of OUT naming
    another RUN than the one OUT discharges, or an option other than the one
    OUT was started with, is refused naming it (ValueError).

    ``--coordinates`` (default: the fill's own ``run.coordinates``) sets the
    discharge's ``run.coordinates``; ``physical`` takes the fill's ``[units]``
    (refused without them).
    """
    out, fill = Path(args.output), Path(args.fill)
    if out.resolve() == fill.resolve() or fill.resolve() in out.resolve().parents:
        raise ValueError(f"--output = {args.output!r}: a discharge never writes into the "
                         "fill's directory RUN; give another OUT")
    if getattr(args, "dry_run", False) and args.resume:
        raise ValueError("--dry-run and --resume: a dry run estimates a new discharge (give "
                         "one of them)")
    again = f"fipy-granular {NAME} {args.fill} -o {args.output} --resume"
    keys = {"fill": str(fill.resolve())}
    for option, key in OPTIONS.items():
        if getattr(args, option, None) is not None:
            keys[key] = getattr(args, option)
    if getattr(args, "no_surface_flow", False):
        keys["surface_flow"] = False
    coords = getattr(args, "coordinates", None)
    if args.resume:
        ours = _discharge_in(out)
        if ours is not None:
            if not _same_fill(ours["discharge"].get("fill"), args.fill):
                named = ours["discharge"].get("fill")
                raise ValueError(f"discharge.fill = {keys['fill']!r}: not the fill OUT "
                                 f"discharges; continue OUT with `fipy-granular run --resume "
                                 f"{args.output}` (from its own copy of its fill, fill.npz: "
                                 f"{named!r}, moved or not), or discharge RUN anew "
                                 "(--overwrite, or another OUT)")
            alone = (out / _snapshot()).is_file()
            if alone and len(keys) == 1 and coords is None:
                return None, out, again
            _check_options(ours, keys, coords, args)
            if alone and not fill.is_dir():
                raise ValueError(f"discharge.fill = {keys['fill']!r}: no such directory; a "
                                 "--resume with options reads the fill again; without them "
                                 "(--resume alone) it goes on from OUT's own copy of the fill "
                                 "(fill.npz)")
            if isinstance(ours["discharge"].get("fill_state"), str):
                # the fill this discharge began with: a fill changed since is named as such
                keys["fill_state"] = ours["discharge"]["fill_state"]
    cfg = {NAME: keys}
    _coordinates(cfg, coords, args)
    return cfg, out, again


def _snapshot():
    from .fill import SNAPSHOT
    return SNAPSHOT


def _read(path):
    """The TOML table of ``path`` (an untrusted file), or None when it is not readable."""
    from ...config.files import read_toml
    from ...errors import ConfigError
    try:
        raw = read_toml(path)
    except (ConfigError, OSError):
        return None
    return raw if isinstance(raw, dict) else None


def _discharge_in(out):
    """OUT's config (its ``config.toml``) when it is a discharge's of a named fill, else None."""
    raw = _read(out / "config.toml")
    c = None if raw is None else raw.get(NAME)
    return raw if isinstance(c, dict) and isinstance(c.get("fill"), str) else None


def _same_fill(named, given):
    """Whether the fill a discharge's config names is the directory ``given``."""
    from ...errors import ConfigError
    from .fill import fill_path
    try:
        return fill_path(named) == fill_path(str(given))
    except (ConfigError, TypeError, ValueError):
        return False


def _check_options(ours, keys, coords, args):
    """A --resume's options against those OUT's discharge was started with (its resolved
    config): one that differs is named (ValueError), not a 'different config'."""
    c, r = ours[NAME], ours.get("run") if isinstance(ours.get("run"), dict) else {}
    given = [(f"--{k.replace('_', '-')}", k, v) for k, v in keys.items() if k != "fill"]
    if coords is not None:
        given.append(("--coordinates", "coordinates", coords))
    differ = []
    for option, key, value in given:
        if option == "--surface-flow":
            option = "--no-surface-flow"
        began = r.get(key, "grains") if key == "coordinates" else c.get(key)
        if began != value:
            shown = "" if option == "--no-surface-flow" else f" = {value!r}"
            differ.append(f"{option}{shown} (it began with "
                          f"{'run' if key == 'coordinates' else NAME}.{key} = {began!r})")
    if differ:  # every option that differs, in one line
        raise ValueError(f"{'; '.join(differ)}: the discharge in {args.output!r} began "
                         "otherwise (its config.toml); a --resume continues it as it began: "
                         "give its options or none, or start anew with --overwrite")


def _coordinates(cfg, coords, args):
    """``run.coordinates`` of the discharge: ``coords``, else the fill's own; ``physical``
    copies the fill's ``[units]`` (a fill without them is refused, ValueError)."""
    from ...config.run import COORDINATES
    fill_cfg = _read(Path(args.fill) / "config.toml")
    if coords is None:
        run = (fill_cfg or {}).get("run")
        coords = run.get("coordinates") if isinstance(run, dict) else None
        if coords not in COORDINATES:
            coords = "grains"  # (a fill's own value is checked when the fill is read)
    if coords not in COORDINATES:
        raise ValueError(f"--coordinates = {coords!r}: must be 'grains' or 'physical'")
    if coords == "grains":
        return
    cfg["run"] = {"coordinates": "physical"}
    if fill_cfg is None:
        return  # not a fill's directory: refused as such when the config is resolved
    units = fill_cfg.get("units")
    if not isinstance(units, dict) or not units.get("grain_size"):
        raise ValueError(f"--coordinates = 'physical': the fill {args.fill!r} has no [units] "
                         "grain size (its series are in grain units); give --coordinates "
                         "grains")
    if "cylinder" in fill_cfg and args.rate is not None:
        raise ValueError(f"--rate = {args.rate!r} and --coordinates = 'physical': a "
                         "cylinder's rate is a volume per time in grain units (v d^2), which a "
                         "discharge in the fill's [units] does not take; leave --rate out "
                         "(Beverloo's law) or give --coordinates grains")
    cfg["units"] = dict(units)
