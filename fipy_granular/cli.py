"""The ``fipy-granular`` command: a thin face on the package.

Exit status: 0 done, 1 the run failed or a write failed (the message says
why and what to change; the last good files are kept), 2 bad input (one
line naming the key and value; nothing written), 130 interrupted (a
checkpoint was written; ``--resume`` continues).  Never a traceback.
"""

import argparse
import json
import os
import sys
from pathlib import Path

from .run.signals import exit_interrupted, signals_ignored

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise _BadInput(f"{self.prog}: {message}")


class _BadInput(Exception):
    pass


def _parser():
    p = _Parser(prog="fipy-granular",
                description="Segregation and stratification of granular mixtures poured into "
                            "a 2-D silo (canonical model of Boutreux, Makse and de Gennes).")
    from . import __version__
    p.add_argument("--version", action="version", version=f"fipy-granular {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a silo fill (the main job)",
                       description="Run a silo fill. Without CONFIG: the built-in default, an "
                                   "equal mixture of small smooth and large rough grains "
                                   "stratifying in a silo 100 grains wide.")
    r.add_argument("config", nargs="?", help="TOML config (see `fipy-granular init`)")
    r.add_argument("--output", "-o", default=None,
                   help="output directory (default: silo-output, or the --resume directory)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    r.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the run in DIR from its last checkpoint")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    r.add_argument("--force", action="store_true",
                   help="run even a run whose stepping would take more than a week, or "
                        "whose output's upper bound exceeds the free disk")
    r.add_argument("--dry-run", action="store_true",
                   help="print what the run would cost (cells, steps, memory, disk, time) "
                        "and stop")

    from .geometries import DEFAULT, GEOMETRIES, examples
    i = sub.add_parser("init", help="write an annotated example config")
    i.add_argument("file", nargs="?", default=f"{DEFAULT}.toml",
                   help=f"where (default {DEFAULT}.toml)")
    i.add_argument("--overwrite", action="store_true", help="replace an existing file")
    kinds = [g for g in GEOMETRIES if examples().get(g, True)]
    i.add_argument("--kind", choices=kinds, default=DEFAULT,
                   help=f"the geometry: {', '.join(kinds)} (default {DEFAULT})")

    sub.add_parser("presets", help="list the mixture presets")

    n = sub.add_parser("info", help="summarise an output directory")
    n.add_argument("directory")

    d = sub.add_parser("redraw", help="draw the pictures of a finished run again")
    d.add_argument("directory")
    d.add_argument("--quiet", "-q", action="store_true", help="no progress output")

    w = sub.add_parser("sweep", help="run a parameter sweep on Dask",
                       description="Run every case of a sweep file on a Dask cluster: a local "
                                   "one (one single-threaded worker per core) or, with "
                                   "--scheduler, an existing one. A re-run skips finished cases.")
    w.add_argument("sweep", help="sweep file (TOML: mode, vtk, [base], [axes])")
    w.add_argument("--output", "-o", default="sweep-output", help="sweep directory")
    w.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    w.add_argument("--workers", type=int, default=None,
                   help="workers of the local cluster (default: one per core)")
    w.add_argument("--quiet", "-q", action="store_true", help="no progress output")

    from .geometries import commands
    for name, command in commands().items():  # the geometries' own subcommands
        command.add_parser(sub)

    s = sub.add_parser("steady", help="steady filling profiles (section 'Segregation in the "
                                      "filling of a silo')")
    s.add_argument("--preset", default=None, help="mixture preset (default case-b)")
    s.add_argument("--config", default=None, help="take the mixture from a TOML config")
    s.add_argument("--length", type=float, default=None,
                   help="silo width L (grain sizes; default the --config's, else 100)")
    s.add_argument("--feed-fraction", type=float, default=None,
                   help="J_1 / (J_1 + J_2) (default the --config's constant feed, else 0.5)")
    s.add_argument("--leading-order", action="store_true",
                   help="the paper's leading order (eqs. theta, phii) instead of the exact form")
    s.add_argument("--points", type=int, default=200, help="number of positions along the slope")
    s.add_argument("--json", action="store_true",
                   help="print the profile as one JSON object (default: a short summary)")
    s.add_argument("--plot", metavar="FILE.png", default=None, help="draw the profiles")
    s.add_argument("--overwrite", action="store_true", help="replace an existing --plot file")
    return p


def _cmd_run(args):
    from .config.api import load
    from .run.job import run_job
    from .run.report import dry_run
    if args.overwrite and args.resume:
        raise _BadInput(f"--overwrite and --resume {args.resume}: contradictory (--overwrite "
                        "replaces an earlier run, --resume continues it); give one of them")
    cfg = load(args.config) if args.config else None
    if args.dry_run:
        if args.resume:
            raise _BadInput("--dry-run and --resume: a dry run estimates a new run")
        print("\n".join(dry_run(cfg)))
        return 0
    if args.resume:
        if args.output and Path(args.output) != Path(args.resume):
            raise _BadInput(f"--output = {args.output!r}: with --resume the output is the "
                            "resumed directory")
        output, resume = args.resume, True
    else:
        output, resume = args.output or "silo-output", False
    from .run.job import Interrupted
    try:
        result = run_job(cfg, output=output, overwrite=args.overwrite, resume=resume,
                         quiet=args.quiet, force=args.force)
    except Interrupted as exc:
        print(f"interrupted by signal {exc.args[0]}: checkpoint written in {output}; continue "
              f"with `fipy-granular run --resume {output}`", file=sys.stderr)
        return 130
    except KeyboardInterrupt:  # outside the stepping: while loading, or writing the results
        print(_stopped_early(output, f"fipy-granular run --resume {output}"), file=sys.stderr)
        return 130
    with signals_ignored():  # the run is complete: a Ctrl-C while it is reported is moot
        if not args.quiet:
            _report_done(output, result)
    return 0


def _stopped_early(out, again):
    """The line of a Ctrl-C outside the stepping (while loading, or writing the results) of a
    run into ``out``: what ``out`` holds and the command ``again`` that goes on."""
    out = Path(out)
    if (out / "checkpoint.npz").is_file():
        return f"interrupted: continue with `{again}`"
    if (out / "config.toml").is_file():
        return (f"interrupted before the first checkpoint: {out} holds its config.toml only; "
                f"`{again}` starts it from there")
    if out.is_dir() and not any(out.iterdir()):
        return f"interrupted before the run started; {out} is left empty"
    return "interrupted before the run started; nothing was written"


def _cmd_geometry(args, command):
    """A geometry's own subcommand: its config, run through the same job as ``run``."""
    from .run.job import Interrupted, run_job
    try:
        cfg, out, again = command.config_of(args)
    except ValueError as exc:
        raise _BadInput(str(exc)) from None
    if args.resume and getattr(args, "overwrite", False):
        raise _BadInput("--overwrite and --resume: contradictory (--overwrite replaces an "
                        "earlier run, --resume continues it); give one of them")
    if getattr(args, "dry_run", False):  # the run's own estimate of this config; no writes
        from .run.report import dry_run
        print("\n".join(dry_run(cfg)))
        return 0
    try:
        result = run_job(cfg, output=out, resume=args.resume, quiet=args.quiet,
                         overwrite=getattr(args, "overwrite", False))
    except Interrupted as exc:
        print(f"interrupted by signal {exc.args[0]}: checkpoint written in {out}; continue "
              f"with `{again}`", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(_stopped_early(out, again), file=sys.stderr)
        return 130
    if not args.quiet:
        _report_done(out, result)
    return 0


def _report_done(output, result):
    """The lines of a run finished in ``output``: steps, times, mass residual, the kind's
    closing words (the silo: the one layer measurement, with its window), the notes."""
    from .config.api import load
    from .geometries import geometry_of
    mb = result["mass_balance"]
    print(f"done: {result['steps']} steps in {result['elapsed_s']:.1f} s "
          f"({result['wall_time_s']:.1f} s computing); mass residual "
          f"{max(abs(v['relative_residual']) for v in mb.values()):.1e}; "
          f"{geometry_of(load(Path(output) / 'config.toml')).done_text(result)}; "
          f"output in {output}")
    for note in result.get("notes", []):
        print(f"note: {note}")


def _check_target(name, path, overwrite):
    """Refuse, in one line, a file to write that exists and is not a regular file (after
    links: a device, pipe, socket or directory; the config reader's words), or that exists
    without --overwrite.  The writes are atomic: a link is replaced, its target kept."""
    where = f"{name} = {path!r}"
    if not path or os.path.isdir(path):
        raise _BadInput(f"{where}: {'is a directory' if path else 'empty'}; give a file name")
    if os.path.exists(path) and not os.path.isfile(path):
        raise _BadInput(f"{where}: not a regular file (a device, pipe or socket)")
    if os.path.lexists(path) and not overwrite:
        raise _BadInput(f"{where}: exists; give --overwrite to replace it")
    parent = Path(path).resolve().parent
    if not parent.is_dir():  # a write error ("the previous file is kept") said otherwise
        raise _BadInput(f"{where}: the directory {str(parent)!r} does not exist")


def _cmd_init(args):
    from .config.api import example_toml
    path = Path(args.file)
    _check_target("file", args.file, args.overwrite)
    from .io.atomic import atomic_write_text
    atomic_write_text(path, example_toml(args.kind))
    print(f"wrote {path}")
    return 0


def _cmd_redraw(args):
    from .run.job import redraw
    names = redraw(args.directory, quiet=args.quiet)
    if not args.quiet:
        print(f"drew {', '.join(names) if names else 'nothing (no pictures for this run)'} in "
              f"{args.directory}")
    return 0


def _cmd_presets(_args):
    from .physics.presets import describe
    print("\n".join(describe()))
    return 0


def _cmd_info(args):
    from .run.report import summarise
    print("\n".join(summarise(args.directory)))
    return 0


def _cmd_sweep(args):
    from .run.sweep import load_sweep, sweep
    if args.workers is not None and args.workers < 1:
        raise _BadInput(f"--workers = {args.workers}: must be >= 1")
    if args.workers is not None and args.scheduler:
        raise _BadInput("--workers and --scheduler: the workers of an existing cluster are its own")
    spec = load_sweep(args.sweep)  # checked before anything starts
    import signal
    try:  # SIGTERM as Ctrl-C: the summary of what finished is kept
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        previous = None
    try:
        ds = sweep(spec, output=args.output, workers=args.workers, scheduler=args.scheduler,
                   progress=not args.quiet)
    except KeyboardInterrupt:  # no sweep.json: stopped before it began, nothing written
        began = (Path(args.output) / "sweep.json").is_file()
        print(f"interrupted: finished cases are kept in {args.output} (and its summary); run "
              "the same command again to complete the others" if began else "interrupted "
              "before the sweep started; nothing was written", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    status = [str(s) for s in ds["status"].values.ravel()]
    failed = status.count("failed")
    with signals_ignored():  # the sweep is done: its report is not cut short
        if not args.quiet:
            before = [str(s) for s in ds["finished"].values.ravel()].count("before")
            print(f"{len(status)} cases: {status.count('done')} done ({before} finished "
                  f"before, not run again), {failed} failed; summary in {args.output}/"
                  "summary.csv and summary.nc")
    return 1 if failed else 0


def _cmd_steady(args):
    from .config.api import load
    from .config.flow import flow_from_config
    from .config.mixture import mixture_from_config
    from .physics import presets
    from .physics.steady import steady_fill
    if args.preset and args.config:
        raise _BadInput("--preset and --config: give one of them")
    length, fraction, flux = 100.0, 0.5, 1.0
    if args.config:
        cfg = load(args.config)
        mix = mixture_from_config(cfg["mixture"])
        from .geometries import DEFAULT  # the steady filling is the default geometry's, the cell's
        silo, feed = cfg.get(DEFAULT), cfg.get("feed") or {}
        if silo is None:
            raise _BadInput(f"--config = {args.config!r}: not a 2-D silo's config (the steady "
                            "filling of this command is the 2-D cell's)")
        length = silo["length"]
        if cfg.get("flow") and not flow_from_config(cfg["flow"], 1.0, 1.0, 1.0).is_paper:
            print(f"note: --config = {args.config!r} has a [flow] law other than the paper's; "
                  "the steady filling below is the paper's thin flow (docs/model.md, section "
                  "4), not that law's", file=sys.stderr)
        if feed.get("kind", "constant") == "constant" and feed.get("J1") is not None:
            fraction = feed["J1"] / (feed["J1"] + feed["J2"])
            flux = feed["J1"] + feed["J2"]
    else:
        mix = presets.get(args.preset or "case-b")
    args.length = length if args.length is None else args.length
    args.feed_fraction = fraction if args.feed_fraction is None else args.feed_fraction
    from .physics.steady import check_points  # the API's rule
    check_points("--points", args.points)
    from .config.base import LENGTH  # the configs' silo.length range (grain sizes)
    if not LENGTH.holds(args.length):
        raise _BadInput(f"--length = {args.length!r}: {LENGTH.text()}")
    length = args.length * mix.grain_size
    if args.plot is not None:
        _check_target("--plot", args.plot, args.overwrite)  # its directory exists too
        if Path(args.plot).suffix.lower() not in (".png", ".pdf", ".svg", ".jpg", ".jpeg"):
            raise _BadInput(f"--plot = {args.plot!r}: give a picture file (.png, .pdf, .svg, "
                            ".jpg)")
    prof = steady_fill(mix, length, args.feed_fraction, exact=not args.leading_order,
                       points=args.points, flux=flux * mix.v * mix.grain_size)
    if args.plot:  # drawn in memory in its suffix's format, then written atomically
        import io
        import matplotlib
        from .geometries.pictures import steady_figure
        from .io.atomic import atomic_write_bytes
        buffer = io.BytesIO()
        with matplotlib.rc_context({"savefig.format": Path(args.plot).suffix.lower()[1:]}):
            steady_figure(prof, buffer)
        atomic_write_bytes(args.plot, buffer.getvalue())
        print(f"wrote {args.plot}")
    if args.json:
        print(json.dumps(prof.to_dict()))
    elif not args.plot:
        print("\n".join(_steady_summary(prof, mix, args)))
    return 0


def _steady_summary(prof, mix, args):
    """A few lines a person reads: the profile at the pour point, mid-slope and the wall."""
    import math
    import numpy as np
    from .physics.steady import power_law_exponent
    d = mix.grain_size
    lines = [f"steady filling, {mix.label or 'mixture'}: L = {args.length:g} d, feed fraction "
             f"J1/(J1+J2) = {args.feed_fraction:g}, "
             f"{'leading order' if args.leading_order else 'exact'}"]
    x = np.asarray(prof.x)
    for where, xi in (("pour point", x[-1]), ("mid-slope", x[len(x) // 2]), ("wall", x[0])):
        k = int(np.argmin(abs(x - xi)))
        theta = math.degrees(prof.theta[k])
        flag = ("" if theta >= 0 else " (below zero: the exact closure's -v/(gamma x) term "
                "within grains of the wall, outside the thin-flow continuum; docs/model.md, "
                "section 7)")
        lines.append(f"  x = {x[k] / d:8.3f} d ({where}): phi1 = {prof.phi1[k]:.4f}, "
                     f"R1/R = {prof.R1[k] / prof.R[k]:.4f}, theta = {theta:.2f} deg{flag}")
    eta = power_law_exponent(mix)
    lines.append(f"  power law at the wall: eta = {eta:.4g}" if math.isfinite(eta)
                 else "  power law at the wall: none (no species vanishes)")
    lines.append("  (--json for the whole profile)")
    return lines


def main(argv=None):
    """Entry point of scripts and tests (``argv`` default ``sys.argv[1:]``); returns the exit
    status.  SIGTERM is a Ctrl-C from the start (the job's own handlers take over once its
    model is built: a SIGTERM while the kernels load gets one line and 130, not the default
    kill)."""
    import signal
    argv = sys.argv[1:] if argv is None else list(argv)
    hook = sys.unraisablehook
    sys.unraisablehook = _unraisable
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        previous = None
    try:
        return _main(argv)
    finally:
        sys.unraisablehook = hook
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _terminate(signum, frame):
    raise KeyboardInterrupt


def shell_main():
    """The ``fipy-granular`` command (and ``python -m fipy_granular``): :func:`main`, and an
    interrupted command exits at once (:func:`~fipy_granular.run.signals.exit_interrupted`)."""
    status = main()
    if status == 130:
        exit_interrupted(status)
    if "distributed" in sys.modules:  # a sweep's Dask closes at exit: a late signal is moot
        signals_ignored().pop_all()  # (left ignored: the process is ending)
    return status


def _unraisable(info):
    """A Ctrl-C that lands in a destructor (llvmlite's, while numba loads) cannot propagate:
    Python would print it as 'Exception ignored' with a traceback and go on.  It is raised
    again (by SIGALRM, which the package uses nowhere else) where the command line catches
    it (one line, exit status 130)."""
    if isinstance(info.exc_value, KeyboardInterrupt):
        import signal

        def again(signum, frame):
            signal.signal(signal.SIGALRM, previous)
            raise KeyboardInterrupt
        # 1 ms later, outside this hook: a handler run inside it would be ignored too
        previous = signal.signal(signal.SIGALRM, again)
        signal.setitimer(signal.ITIMER_REAL, 1e-3)
        return
    sys.__unraisablehook__(info)


def _main(argv):
    from .errors import (CheckpointError, ConfigError, OutputError, ParameterError,
                         SimulationError, WriteError)
    try:
        args = _parser().parse_args(argv)
        for name in ("output", "resume", "directory"):  # every -o, --resume DIR, info/redraw
            if getattr(args, name, None) == "":
                raise _BadInput(f"{'--' * (name != 'directory')}{name} = '': empty; give a "
                                "directory")
        command = {"run": _cmd_run, "init": _cmd_init, "presets": _cmd_presets,
                   "info": _cmd_info, "steady": _cmd_steady, "sweep": _cmd_sweep,
                   "redraw": _cmd_redraw,
                   }.get(args.command)
        if command is None:  # a geometry's own subcommand
            from .geometries import commands
            return _cmd_geometry(args, commands()[args.command])
        return command(args)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (_BadInput, ConfigError, ParameterError, CheckpointError, OutputError) as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (SimulationError, WriteError) as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except MemoryError:
        print("error: out of memory; coarsen the grid or shorten the run (`fipy-granular run "
              "--dry-run CONFIG` estimates a run)", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader of the output went away (`... | head`)
        try:
            sys.stdout = open(os.devnull, "w")  # nothing more to say, not even at exit
        except OSError:
            pass
        return 1
    except OSError as exc:  # a disk or permission problem no writer wrapped
        import errno
        if exc.errno == errno.ENAMETOOLONG:  # a path given too long: bad input, nothing done
            from .errors import quote
            print(f"error: {quote(str(exc.filename or ''), 80)}: file name too long",
                  file=sys.stderr)
            return 2
        print(f"error: {exc.filename or ''}: {exc.strerror or exc}; the last good files are "
              "kept", file=sys.stderr)
        return 1


def _one_line(exc):
    text = " ".join(str(exc).split())
    return text if len(text) <= 400 else text[:380] + "..."


if __name__ == "__main__":
    sys.exit(shell_main())
