"""The discharge's own subcommand: ``fipy-granular discharge RUN -o OUT``.

A light module (no numerics): the command line reads it to build its parser
(:func:`fipy_granular.geometries.commands`), then runs the config
:func:`config_of` gives through the same job as ``fipy-granular run``.
"""

from pathlib import Path

__all__ = ["NAME", "add_parser", "config_of"]

#: the subcommand
NAME = "discharge"
#: ``init --kind discharge`` cannot write an example: a discharge needs a finished fill
EXAMPLE = False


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
    e.add_argument("--resume", action="store_true", help="continue the discharge in OUT")
    e.add_argument("--overwrite", action="store_true",
                   help="replace an earlier discharge (or run) of the package in OUT")
    e.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    return e


def config_of(args):
    """``(raw config, output directory, the command that resumes it)`` of the parsed ``args``.

    A discharge never writes into the fill's directory: an OUT inside RUN is a
    ValueError (one line, exit status 2).  A ``--resume`` without options of a
    discharge of RUN (the command its interruption prints) gives no config
    (None): OUT's own, with the options it was started with and its copy of its
    fill (``fill.npz``), is resumed, whether RUN is still there or not.
    """
    out, fill = Path(args.output), Path(args.fill)
    if out.resolve() == fill.resolve() or fill.resolve() in out.resolve().parents:
        raise ValueError(f"--output = {args.output!r}: a discharge never writes into the "
                         "fill's directory RUN; give another OUT")
    again = f"fipy-granular {NAME} {args.fill} -o {args.output} --resume"
    if args.resume and _stands_alone(out, fill) and not getattr(args, "no_surface_flow", False) \
            and all(getattr(args, k, None) is None for k in ("outlet_width", "outlet_radius",
                                                            "kinematic_b", "rate")):
        return None, out, again
    keys = {"fill": str(fill.resolve())}
    for key, value in (("outlet_width", args.outlet_width),
                       ("outlet_radius", getattr(args, "outlet_radius", None)),
                       ("kinematic_b", args.kinematic_b),
                       ("rate", args.rate)):
        if value is not None:
            keys[key] = value
    if getattr(args, "no_surface_flow", False):
        keys["surface_flow"] = False
    return {NAME: keys}, out, again


def _stands_alone(out, fill):
    """Whether OUT is a discharge of RUN (its config names it) that holds its copy of RUN."""
    from ...config.files import read_toml
    from ...errors import ConfigError
    from .fill import SNAPSHOT, fill_path
    if not (out / SNAPSHOT).is_file():
        return False
    try:
        named = read_toml(out / "config.toml")["discharge"]["fill"]
        return fill_path(named) == fill_path(str(fill))
    except (ConfigError, KeyError, TypeError, OSError):
        return False
