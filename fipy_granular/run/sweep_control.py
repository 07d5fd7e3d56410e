"""The sweep driver's controls: signals as a flag it polls, its workers ended at a stop, and
its progress over cases (:func:`fipy_granular.run.sweep.sweep`)."""

import os

__all__ = ["StopFlag", "kill_workers", "CaseProgress"]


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
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False


def kill_workers(cluster):
    """End this driver's own worker processes at once: a worker busy in a case cannot answer
    a graceful close, which then waits 4 s before killing it (distributed's Nanny.kill).  The
    case killed keeps its last checkpoint; a re-run resumes it."""
    import signal
    for nanny in list(getattr(cluster, "workers", {}).values()):
        pid = getattr(getattr(getattr(nanny, "process", None), "process", None), "pid", None)
        if pid:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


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
