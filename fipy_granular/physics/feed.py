"""Feed schedules: the influx ``(J_1, J_2)`` at the pour point as a function of time.

A schedule is a pure function of the time t (no state, no I/O), so a run
resumed from a checkpoint pours exactly what the uninterrupted run pours.
Every schedule has

- ``rates(t) -> (J1, J2)``: the influx at t (volume per unit time and cell
  width, ``v R_a = J_a`` at x = L; boundary of eq. dot_R, docs/model.md,
  section 3.1; steps landing on breakpoints: docs/model.md, section 6.5);
- ``breakpoints(t0, t1)``: the times in ``(t0, t1]`` where the feed jumps or
  its slope changes (a square wave's edges, a table's rows); the silo lands
  steps on them exactly;
- ``total(t0, t1) -> (V1, V2)``: the exact integral of the rates (the
  ``poured`` volume of the mass balance);
- ``mean() -> (J1, J2)``: the mean influx (over a period; it sets the rise
  rate ``w = (J_1 + J_2) / L``);
- ``max_rate()``: the largest ``J_1 + J_2`` the schedule reaches;
- ``to_dict()`` and :func:`from_dict` for configs and checkpoints.

:func:`as_schedule` turns a pair ``(J1, J2)`` into a :class:`Constant`.

Times are in ``1/gamma``, rates in ``v d`` (grain sizes ``d = v/gamma``).
"""

import math

import numpy as np

from ..errors import ParameterError, check_finite, check_flag, quote

__all__ = ["Constant", "Square", "Sine", "Table", "as_schedule", "from_dict", "SCHEDULES"]


def _number(name, value):
    return check_finite(name, value)  # the package's one check of a number


def _rate(name, value):
    out = _number(name, value)
    if out < 0:
        raise ParameterError(f"{name} = {quote(value)}: must be >= 0")
    return out


def _positive(name, value):
    out = _number(name, value)
    if not out > 0:
        raise ParameterError(f"{name} = {quote(value)}: must be > 0")
    return out


def _pair(name, value):
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {quote(value)}: must be a pair (J1, J2)") from None
    return _rate(f"{name} J1", a), _rate(f"{name} J2", b)


class _Schedule:
    """Common parts; subclasses define ``_F(t)`` (integral from 0) and the rest."""

    kind = None

    def total(self, t0, t1):
        """Exact volumes ``(V1, V2)`` poured between ``t0`` and ``t1`` (``t0 <= t1``)."""
        a, b = self._F(float(t1)), self._F(float(t0))
        return (a[0] - b[0], a[1] - b[1])

    def max_rate(self):
        """The largest ``J_1 + J_2`` the schedule reaches."""
        raise NotImplementedError

    def edge_count(self, t0, t1):
        """An upper bound of the breakpoints in ``(t0, t1]``, without listing them.

        A run takes at least one step per piece between breakpoints (its steps
        land on each), so a step count is at least this: the estimates add it
        (a square wave of a tiny period is a run of a step per edge).
        """
        return 0

    def time_to_pour(self, volume):
        """The time ``t`` at which ``V_1 + V_2`` poured since 0 reaches ``volume`` (exactly).

        Bisection on the exact integral (to 1e-12 relative): a table without
        ``repeat`` that ends high or low, a square wave stopped mid-period,
        are all timed right (``volume / mean`` is not).  Raises
        :class:`ParameterError` if the feed stops before ``volume`` is poured.
        """
        volume = float(volume)
        if not volume > 0:
            return 0.0
        poured = lambda t: sum(self.total(0.0, t))  # noqa: E731 - non-decreasing in t
        hi = max(volume / max(self.max_rate(), 1e-300), 1e-300)
        for _ in range(200):
            if poured(hi) >= volume:
                break
            hi *= 2.0
        else:
            raise ParameterError(f"feed = {quote(self.to_dict())}: stops before the volume "
                                 f"{volume:g} is poured")
        lo = 0.0
        while hi - lo > 1e-12 * hi:
            mid = 0.5 * (lo + hi)
            if poured(mid) >= volume:
                hi = mid
            else:
                lo = mid
        return hi

    def __eq__(self, other):
        return type(self) is type(other) and self.to_dict() == other.to_dict()

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k != "kind")
        return f"{type(self).__name__}({args})"


class Constant(_Schedule):
    """A steady feed ``(J1, J2)``: what a plain pair means.

    Parameters
    ----------
    J1, J2 : float
        Influx of each species (>= 0, not both 0).
    """

    kind = "constant"

    def __init__(self, J1, J2):
        self.J1, self.J2 = _rate("feed J1", J1), _rate("feed J2", J2)
        if not self.J1 + self.J2 > 0:
            raise ParameterError(f"feed = {quote((J1, J2))}: J1 + J2 must be > 0")

    def rates(self, t):
        return (self.J1, self.J2)

    def breakpoints(self, t0, t1):
        return []

    def _F(self, t):
        return (self.J1 * t, self.J2 * t)

    def total(self, t0, t1):
        dt = float(t1) - float(t0)
        return (self.J1 * dt, self.J2 * dt)

    def mean(self):
        return (self.J1, self.J2)

    def max_rate(self):
        return self.J1 + self.J2

    def to_dict(self):
        return dict(kind=self.kind, J1=self.J1, J2=self.J2)


class Square(_Schedule):
    """A square wave: ``(J1, J2)`` for a fraction ``duty`` of each period, ``low`` otherwise.

    Period k is high on ``[(k + phase) P, (k + phase + duty) P)`` and low
    until ``(k + 1 + phase) P``; the edges are the breakpoints.

    Parameters
    ----------
    J1, J2 : float
        High influx of each species.
    period : float
        P (time, > 0).
    duty : float
        Fraction of the period at the high feed, in (0, 1].
    low : float or (float, float)
        The low feed: a pair, or a factor of ``(J1, J2)`` in [0, 1]; default
        0 (the pour stops).
    phase : float
        Fraction of a period by which the wave is delayed, in [0, 1).
    """

    kind = "square"

    def __init__(self, J1, J2, period, duty=0.5, low=0.0, phase=0.0):
        self.J1, self.J2 = _rate("feed J1", J1), _rate("feed J2", J2)
        self.period = _positive("feed period", period)
        self.duty = _number("feed duty", duty)
        if not 0 < self.duty <= 1:
            raise ParameterError(f"feed duty = {quote(duty)}: must lie in (0, 1]")
        if np.ndim(low) == 0:
            factor = _number("feed low", low)
            if not 0 <= factor <= 1:
                raise ParameterError(f"feed low = {quote(low)}: a factor must lie in [0, 1]")
            self.low = (factor * self.J1, factor * self.J2)
        else:
            self.low = _pair("feed low", low)
        self.phase = _number("feed phase", phase)
        if not 0 <= self.phase < 1:
            raise ParameterError(f"feed phase = {quote(phase)}: must lie in [0, 1)")
        if not self.J1 + self.J2 > 0:
            raise ParameterError(f"feed = {quote((J1, J2))}: J1 + J2 must be > 0")

    def _edges(self, k):
        P = self.period
        return (k + self.phase) * P, (k + self.phase + self.duty) * P

    def rates(self, t):
        t = float(t)
        k = math.floor(t / self.period - self.phase)
        for j in (k - 1, k, k + 1):
            up, down = self._edges(j)
            if up <= t < down:
                return (self.J1, self.J2)
        return self.low

    def breakpoints(self, t0, t1):
        t0, t1 = float(t0), float(t1)
        out = []
        k = math.floor(t0 / self.period - self.phase) - 1
        while True:
            up, down = self._edges(k)
            if up > t1:
                break
            for e in (up, down):
                if t0 < e <= t1 and (not out or e > out[-1]):
                    out.append(e)
            k += 1
        return out

    def edge_count(self, t0, t1):
        return 2 * math.ceil(max(float(t1) - float(t0), 0.0) / self.period) + 2

    def _F(self, t):
        P, D = self.period, self.duty
        # high on [phase P + k P, phase P + (k + D) P): s is the time since the wave began
        s = t - self.phase * P
        n = math.floor(s / P)
        r = s - n * P
        high = n * D * P + min(max(r, 0.0), D * P)
        # an antiderivative (the wave extends periodically before t = 0): use differences
        low_time = t - high
        return (self.J1 * high + self.low[0] * low_time, self.J2 * high + self.low[1] * low_time)

    def mean(self):
        D = self.duty
        return (D * self.J1 + (1 - D) * self.low[0], D * self.J2 + (1 - D) * self.low[1])

    def max_rate(self):
        return max(self.J1 + self.J2, sum(self.low))

    def to_dict(self):
        return dict(kind=self.kind, J1=self.J1, J2=self.J2, period=self.period, duty=self.duty,
                    low=list(self.low), phase=self.phase)


class Sine(_Schedule):
    """A sinusoidal feed ``J_a(t) = J_a (1 + amplitude sin(2 pi (t / period + phase)))``.

    Smooth: no breakpoints.  The silo pours over each step the exact mean of
    the schedule over that step (``total(t, t + dt) / dt``), so the mass
    balance holds to round-off and the influx is second order in dt.

    Parameters
    ----------
    J1, J2 : float
        Mean influx of each species.
    period : float
        Period (time, > 0).
    amplitude : float
        Relative amplitude in [0, 1] (the feed never turns negative).
    phase : float
        Fraction of a period, in [0, 1).
    """

    kind = "sine"

    def __init__(self, J1, J2, period, amplitude, phase=0.0):
        self.J1, self.J2 = _rate("feed J1", J1), _rate("feed J2", J2)
        if not self.J1 + self.J2 > 0:
            raise ParameterError(f"feed = {quote((J1, J2))}: J1 + J2 must be > 0")
        self.period = _positive("feed period", period)
        self.amplitude = _number("feed amplitude", amplitude)
        if not 0 <= self.amplitude <= 1:
            raise ParameterError(f"feed amplitude = {quote(amplitude)}: must lie in [0, 1]")
        self.phase = _number("feed phase", phase)
        if not 0 <= self.phase < 1:
            raise ParameterError(f"feed phase = {quote(phase)}: must lie in [0, 1)")

    @property
    def omega(self):
        return 2 * math.pi / self.period

    def rates(self, t):
        m = 1 + self.amplitude * math.sin(self.omega * float(t) + 2 * math.pi * self.phase)
        return (self.J1 * m, self.J2 * m)

    def breakpoints(self, t0, t1):
        return []

    def _F(self, t):
        w, p = self.omega, 2 * math.pi * self.phase
        s = t + self.amplitude * (math.cos(p) - math.cos(w * t + p)) / w
        return (self.J1 * s, self.J2 * s)

    def mean(self):
        return (self.J1, self.J2)

    def max_rate(self):
        return (self.J1 + self.J2) * (1 + self.amplitude)

    def to_dict(self):
        return dict(kind=self.kind, J1=self.J1, J2=self.J2, period=self.period,
                    amplitude=self.amplitude, phase=self.phase)


class Table(_Schedule):
    """A feed given by rows ``(t_k, J1_k, J2_k)``.

    ``interpolation="step"``: ``J = J_k`` on ``[t_k, t_{k+1})``;
    ``"linear"``: linear between the rows.  After the last row the feed
    keeps its last value, or, with ``repeat``, the table repeats with period
    ``t_n`` (the last row then only closes the period: with ``"step"`` its
    values are not used).  The rows are the breakpoints.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing, starting at 0 (at least two rows).
    J1s, J2s : sequence of float
        Influx of each species at the rows (>= 0).
    interpolation : {"step", "linear"}
    repeat : bool
    """

    kind = "table"

    def __init__(self, times, J1s, J2s, interpolation="step", repeat=False):
        try:
            t = np.array(times, dtype=float).ravel()
            j1 = np.array(J1s, dtype=float).ravel()
            j2 = np.array(J2s, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ParameterError(f"feed times = {quote(times)}: times, J1s and J2s must be "
                                 "numbers") from None
        if t.size < 2 or j1.shape != t.shape or j2.shape != t.shape:
            raise ParameterError(f"feed times = {quote(times)}: need at least two rows and "
                                 "as many J1s and J2s")
        if not (np.all(np.isfinite(t)) and t[0] == 0 and np.all(np.diff(t) > 0)):
            raise ParameterError(f"feed times = {quote(times)}: must start at 0 and increase")
        for name, j in (("feed J1s", j1), ("feed J2s", j2)):
            if not (np.all(np.isfinite(j)) and np.all(j >= 0)):
                raise ParameterError(f"{name} = {quote(j.tolist())}: must be finite and >= 0")
        if interpolation not in ("step", "linear"):
            raise ParameterError(f"feed interpolation = {quote(interpolation)}: must be "
                                 "'step' or 'linear'")
        self.times, self.J1s, self.J2s = t, j1, j2
        self.interpolation = interpolation
        self.repeat = check_flag("repeat", repeat)
        self._cum = np.zeros((2, t.size))  # integral from 0 to each row
        h = np.diff(t)
        for a, j in enumerate((j1, j2)):
            piece = h * j[:-1] if interpolation == "step" else 0.5 * h * (j[:-1] + j[1:])
            self._cum[a, 1:] = np.cumsum(piece)
        if not self.mean()[0] + self.mean()[1] > 0:
            raise ParameterError(f"feed J1s = {quote(j1.tolist())}: the feed is zero throughout")

    @property
    def period(self):
        return float(self.times[-1])

    def _split(self, t):
        """``(n, s)``: whole periods before t and the time within the table (no repeat: n=0)."""
        if self.repeat:
            n = math.floor(t / self.period)
            s = t - n * self.period
            if s >= self.period:  # round-off
                n, s = n + 1, 0.0
            return n, s
        return 0, t

    def _row(self, s):
        return min(int(np.searchsorted(self.times, s, side="right")) - 1, self.times.size - 1)

    def _local(self, s, a):
        j = (self.J1s, self.J2s)[a]
        k = self._row(s)
        if k >= self.times.size - 1:
            return float(j[-1])
        if self.interpolation == "step":
            return float(j[k])
        t0, t1 = self.times[k], self.times[k + 1]
        return float(j[k] + (j[k + 1] - j[k]) * (s - t0) / (t1 - t0))

    def rates(self, t):
        _, s = self._split(float(t))
        return (self._local(s, 0), self._local(s, 1))

    def breakpoints(self, t0, t1):
        t0, t1 = float(t0), float(t1)
        if not self.repeat:
            return [float(x) for x in self.times if t0 < x <= t1]
        out = []
        n = math.floor(t0 / self.period)
        while n * self.period <= t1:
            for x in self.times[:-1]:
                e = n * self.period + float(x)
                if t0 < e <= t1 and (not out or e > out[-1]):
                    out.append(e)
            n += 1
        return out

    def edge_count(self, t0, t1):
        if not self.repeat:
            return int(np.count_nonzero((self.times > float(t0)) & (self.times <= float(t1))))
        periods = math.ceil(max(float(t1) - float(t0), 0.0) / self.period) + 1
        return (self.times.size - 1) * periods

    def _F_local(self, s, a):
        j = (self.J1s, self.J2s)[a]
        k = self._row(s)
        base = self._cum[a, k]
        if k >= self.times.size - 1:
            return base + float(j[-1]) * (s - self.times[-1])
        ds = s - self.times[k]
        if self.interpolation == "step":
            return base + float(j[k]) * ds
        return base + 0.5 * ds * (float(j[k]) + self._local(s, a))

    def _F(self, t):
        n, s = self._split(t)
        return tuple(float(n * self._cum[a, -1] + self._F_local(s, a)) for a in (0, 1))

    def mean(self):
        """Mean over one period ``[0, t_n]`` (without ``repeat``: over the rows' span)."""
        return (self._cum[0, -1] / self.period, self._cum[1, -1] / self.period)

    def max_rate(self):
        j = self.J1s + self.J2s
        if self.interpolation == "step" and self.repeat:
            j = j[:-1]
        return float(j.max())

    def to_dict(self):
        return dict(kind=self.kind, times=self.times.tolist(), J1s=self.J1s.tolist(),
                    J2s=self.J2s.tolist(), interpolation=self.interpolation, repeat=self.repeat)


SCHEDULES = {cls.kind: cls for cls in (Constant, Square, Sine, Table)}


def from_dict(data):
    """The schedule a :meth:`to_dict` describes (``kind`` names the class)."""
    if not isinstance(data, dict) or data.get("kind") not in SCHEDULES:
        kind = data.get("kind") if isinstance(data, dict) else data
        raise ParameterError(f"feed kind = {quote(kind)}: must be one of "
                             f"{', '.join(SCHEDULES)}")
    args = {k: v for k, v in data.items() if k != "kind"}
    try:
        return SCHEDULES[data["kind"]](**args)
    except TypeError as exc:
        raise ParameterError(f"feed = {quote(data)}: {exc}") from None


def as_schedule(feed):
    """A schedule from a schedule, a ``to_dict`` dict or a pair ``(J1, J2)`` (:class:`Constant`)."""
    if isinstance(feed, _Schedule):
        return feed
    if isinstance(feed, dict):
        return from_dict(feed)
    try:
        J1, J2 = feed
    except (TypeError, ValueError):
        raise ParameterError(f"feed = {quote(feed)}: must be a pair (J1, J2) or a "
                             "schedule") from None
    return Constant(J1, J2)
