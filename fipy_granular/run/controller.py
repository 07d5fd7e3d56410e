"""One owner of time: advance a model to the output times and call the handlers.

After PyClaw's ``Controller`` (it owns the output times and the writers; the
solver only evolves the state to a given time) and Dedalus' output handlers
(cadences in simulated time and in wall time).  A *model* is anything with

- ``t`` (simulated time) and ``steps`` (steps taken so far);
- ``advance(t_end, max_steps)``: step towards ``t_end``, landing on it
  exactly, taking at most ``max_steps`` steps; returns the steps taken and
  raises :class:`~fipy_granular.errors.SimulationError` when the state breaks;
- ``cells`` (optional): the number of cells a step updates.

Pausing after any number of steps must not change the steps a model takes
(each step depends only on the state and on ``t_end``), so a run that is
stopped, checkpointed and resumed takes exactly the steps and writes exactly
the frames of an uninterrupted one.  Every model of :mod:`fipy_granular.geometries` is such a model.

Handlers:

- *frame handlers* ``fn(model, k)`` are called at the frame times (simulated
  time): frame ``k`` at ``times[k]``;
- *wall handlers* ``fn(model)`` are called when at least ``wall_dt`` seconds
  of wall time have passed since their last call (checked between chunks);
- a stop flag (:meth:`Controller.request_stop`, e.g. from a signal handler)
  ends :meth:`Controller.run` between two chunks, or during the frame being
  written while none of it is on disk: before its first handler, or inside that
  handler where it calls :meth:`Controller.check_stop` between its parts (the
  large XDMF deposit).  A frame left so is not counted: the model stands at its
  time and a resumed run writes it again, whole.  A frame one of whose handlers
  has written is finished first.
  Chunks are sized by wall time (``chunk_seconds``), so a stop is honoured within
  about that long, or one part of a frame, whatever the size of the model.
"""

import math
import time


__all__ = ["Controller", "FrameInterrupted", "frame_times"]


class FrameInterrupted(Exception):
    """Raised by :meth:`Controller.check_stop` inside a frame handler: the frame is left."""


def frame_times(until, every=None, frames=None, start=0.0):
    """Output times from ``start`` to ``until``: whole multiples of ``every``, or ``frames`` equal parts.

    The list starts at ``start`` (frame 0, the initial state) and always ends
    at ``until``.

    Examples
    --------
    >>> frame_times(10.0, frames=4)
    [0.0, 2.5, 5.0, 7.5, 10.0]
    >>> frame_times(10.0, every=4.0)
    [0.0, 4.0, 8.0, 10.0]
    """
    until = float(until)
    if frames is not None:
        n = int(frames)
        return [start + (until - start) * k / n for k in range(n)] + [until]
    every = float(every)
    out = [float(start)]
    k = math.floor(start / every * (1 + 1e-12)) + 1
    while k * every < until * (1 - 1e-12):
        out.append(k * every)
        k += 1
    out.append(until)
    return out


class Controller:
    """Advance ``model`` through the frame ``times`` and call the handlers on their cadences.

    Parameters
    ----------
    model
        The model (see the module docstring).
    times : sequence of float
        Frame times, ascending; the last is the end of the run.  Frame 0 is
        normally the initial time.
    frames_done : int
        Frames already written (a resumed run): the next frame is
        ``times[frames_done]``.
    chunk_seconds : float
        Wall time of one chunk of steps between two looks at the handlers and
        the stop flag.
    clock : callable
        Wall clock for the cadences and the chunk sizes (``time.monotonic``);
        tests may give their own.
    """

    def __init__(self, model, times, frames_done=0, chunk_seconds=0.1, clock=time.monotonic):
        self.model = model
        self.times = [float(t) for t in times]
        if not self.times or any(b < a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("times: must be a non-empty ascending list")
        self.frames_done = int(frames_done)
        self.chunk_seconds = float(chunk_seconds)
        self.clock = clock
        self.frame_handlers = []
        self.wall_handlers = []  # [wall_dt, fn, last_call]
        self.stop_reason = None
        self._frame_open = False
        self._seconds_per_step = None
        self._last_chunk = 1

    def add_frame_handler(self, fn):
        """Call ``fn(model, k)`` at each frame ``k`` (in the order handlers were added)."""
        self.frame_handlers.append(fn)
        return fn

    def add_wall_handler(self, fn, wall_dt):
        """Call ``fn(model)`` between chunks once ``wall_dt`` seconds have passed since its last call."""
        self.wall_handlers.append([float(wall_dt), fn, self.clock()])
        return fn

    def request_stop(self, reason="stop"):
        """Ask :meth:`run` to return at the next chunk boundary (safe in a signal handler)."""
        self.stop_reason = reason

    def check_stop(self):
        """Raise :class:`FrameInterrupted` if a stop was asked for while nothing of the
        frame being written is on disk yet (before its first handler has returned): the
        first handler calls it between the parts of a long write (the XDMF deposit), and
        :meth:`run` returns ``"stopped"`` with the frame not counted.  Once a handler of
        the frame has returned, the frame is finished and the stop taken after it, so a
        directory left stopped lists on disk exactly the frames its checkpoint counts."""
        if self.stop_reason is not None and self._frame_open:
            raise FrameInterrupted(self.stop_reason)

    def call_wall_handlers(self):
        """Call the wall handlers that are due."""
        now = self.clock()
        for entry in self.wall_handlers:
            wall_dt, fn, last = entry
            if now - last >= wall_dt:
                fn(self.model)
                entry[2] = self.clock()

    def _chunk_steps(self):
        """One step first; then as many as fill ``chunk_seconds``, growing at most 16-fold."""
        if self._seconds_per_step is None:
            return 1
        n = int(self.chunk_seconds / max(self._seconds_per_step, 1e-12))
        return max(1, min(n, 16 * self._last_chunk))

    def run(self):
        """Advance to the end, or until a stop is requested.

        Returns
        -------
        str
            ``"done"`` when the last frame has been written, ``"stopped"``
            when a stop was requested first (``stop_reason`` says why).
        """
        model = self.model
        while self.frames_done < len(self.times):
            target = self.times[self.frames_done]
            while model.t < target:
                if self.stop_reason is not None:
                    return "stopped"
                n = self._last_chunk = self._chunk_steps()
                start = self.clock()
                taken = model.advance(target, max_steps=n)
                elapsed = self.clock() - start
                if taken > 0:
                    self._seconds_per_step = elapsed / taken
                self.call_wall_handlers()
            try:
                self._frame_open = True  # until its first handler returns
                for fn in self.frame_handlers:
                    self.check_stop()  # the frame is written again by a resumed run
                    fn(model, self.frames_done)
                    self._frame_open = False  # a frame begun on disk is finished
            except FrameInterrupted:
                return "stopped"
            finally:
                self._frame_open = False
            self.frames_done += 1
            self.call_wall_handlers()
            if self.stop_reason is not None and self.frames_done < len(self.times):
                return "stopped"
        return "done"
