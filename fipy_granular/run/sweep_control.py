"""The sweep driver's controls: signals as a flag it polls, its workers ended at a stop, and
its progress over cases (:func:`fipy_granular.run.sweep.sweep`)."""

import os

from ..errors import ParameterError, check_count, quote

__all__ = ["StopFlag", "kill_workers", "CaseProgress", "check_workers", "connect",
           "WORKERS_PER_CORE"]

#: most worker processes a sweep may start per core of the machine (more only thrash)
WORKERS_PER_CORE = 4


def check_workers(workers):
    """``workers`` as an int in [1, :data:`WORKERS_PER_CORE` x the machine's cores], else a
    one-line ParameterError (100,000 workers hung the driver, growing to 5 GB, deaf to
    signals)."""
    n = check_count("workers", workers, 1)
    cores = os.cpu_count() or 1
    if n > WORKERS_PER_CORE * cores:
        raise ParameterError(f"workers = {n}: at most {WORKERS_PER_CORE * cores} "
                             f"({WORKERS_PER_CORE} per core of this machine's {cores}; the "
                             "default is one per core)")
    return n


def connect(scheduler, timeout=5):
    """A ``dask.distributed.Client`` of the scheduler at ``scheduler``, or a one-line
    ParameterError naming it (a bad address, none listening: ``timeout`` seconds); signals
    meanwhile are a flag, raised as KeyboardInterrupt once the attempt is over."""
    import time
    from dask.distributed import Client
    with StopFlag() as stop:
        end = time.monotonic() + timeout
        while True:  # attempts of a second each: a stop is honoured between them
            try:
                client = Client(scheduler, timeout=1)
                break
            except (OSError, TimeoutError) as exc:  # none listening (yet)
                if stop.signum is not None:
                    raise KeyboardInterrupt from None
                if time.monotonic() < end:
                    continue
                error = exc
            except Exception as exc:  # noqa: BLE001 - a bad address: at once, one line
                if stop.signum is not None:
                    raise KeyboardInterrupt from None
                error = exc
            text = " ".join(str(error).split()) or type(error).__name__
            raise ParameterError(f"scheduler = {quote(scheduler)}: cannot connect "
                                 f"({text[:200]})") from None
        if stop.signum is not None:
            client.close()
            raise KeyboardInterrupt
    return client


class StopFlag:
    """SIGINT and SIGTERM as a flag while a sweep runs (in the main thread): the driver raises
    its KeyboardInterrupt between polls, never inside ``distributed``'s own waits (an
    interrupt there makes its event loop log a NameError traceback, distributed 2026.11)."""

    def __init__(self):
        self.signum, self.previous = None, {}

    def __enter__(self):
        import signal
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self.previous[sig] = signal.signal(sig, self._set)
            except ValueError:  # not the main thread: the signals stay as they were
                break
        return self

    def _set(self, signum, _frame):
        self.signum = signum

    def check(self):
        if self.signum is not None:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        import signal
        for sig, handler in self.previous.items():  # None: set outside Python, the default
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        return False


def kill_workers(cluster):
    """End this driver's own worker processes at once: a worker busy in a case cannot answer
    a graceful close, which then waits 4 s before killing it (distributed's Nanny.kill).  The
    case killed keeps its last checkpoint; a re-run resumes it.  Returns the level the
    ``distributed.nanny`` log had (quietened meanwhile), for the caller to put back."""
    import logging
    import signal
    try:  # a nanny whose worker dies "closing gracefully" closes, not restarts it
        from distributed.core import Status
        gracefully = Status.closing_gracefully
    except (ImportError, AttributeError):
        gracefully = None
    log = logging.getLogger("distributed.nanny")
    level = log.level
    log.setLevel(logging.ERROR)  # no "Restarting worker" (put back by the sweep's close)
    for nanny in list(getattr(cluster, "workers", {}).values()):
        pid = getattr(getattr(getattr(nanny, "process", None), "process", None), "pid", None)
        if pid:
            if gracefully is not None and hasattr(nanny, "status"):
                nanny.status = gracefully
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
    return level


class CaseProgress:
    """A bar (tqdm on a terminal) or log lines over a sweep's cases, with their statuses."""

    def __init__(self, total, enabled=True):
        import sys
        self.total, self.count, self.enabled = total, 0, enabled
        self.counts = {}
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, unit="case", file=sys.stderr)
            except ImportError:
                self.bar = None

    def update(self, status):
        import sys
        self.count += 1
        self.counts[status] = self.counts.get(status, 0) + 1
        if not self.enabled:
            return
        text = ", ".join(f"{v} {k}" for k, v in sorted(self.counts.items()))
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)
        else:
            print(f"[fipy-granular sweep] {self.count}/{self.total} cases ({text})",
                  file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
