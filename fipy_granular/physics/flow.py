"""Flow laws of the rolling phase: the paper's thin flows and the thick-flow picture.

The canonical model (Boutreux, Makse and de Gennes, "Surface flows of
granular mixtures III") takes every rolling grain at the same speed v and lets
the whole rolling layer R exchange grains with the static phase, so that the
exchange rate grows with R.  Its outlook points to thick flows (Boutreux,
Raphael and de Gennes, PRE 58, 4692 (1998), "BRdG"): only a sublayer of
thickness l next to the static phase exchanges grains with it, and the
velocity grows linearly across the layer (a constant shear rate; measured in
the thin cell by Makse, Cizeau and Stanley, PRE 58, 3357 (1998)).  A
:class:`FlowLaw` holds the choices (docs/model.md, section 6.10):

- ``law``: ``"thin"`` (uniform speed v, the paper's, the default) or
  ``"thick"`` (linear profile of shear rate ``shear_rate``: the flux of a
  layer R is ``shear_rate R^2 / 2``, its mean speed ``shear_rate R / 2``);
- ``exchange_depth`` l: the exchange is computed from ``R_a min(R, l) / R``
  (BRdG's sublayer, a hard cap: the thin law below l, a rate independent of R
  above it); ``inf`` is the paper's exchange;
- ``stop_angle``: below it a rolling layer comes to rest at the rate
  ``gamma (stop_angle - theta) R`` (each species at its own share), so that R
  stays bounded where the cap binds; ``None``: no stopping;
- ``percolation_speed`` w_p: the screening of the large grains builds up at a
  finite rate: the small grains that have sunk to the bottom of the layer,
  ``P_1 <= R_1``, grow at ``w_p (R_1 - P_1) / R`` (the unsorted ones sinking
  through the layer R at w_p) and screen with ``e = exp(-lambda P_1 / R)``;
  ``None``: the paper's instant screening (``P_1 = R_1``);
- ``start_angle``: hysteresis; a static cell starts flowing only above it, a
  flowing one stops below ``stop_angle``; the rolling grains on a static cell
  come to rest at ``gamma (start_angle - theta) R``; ``None``: no hysteresis.

Pure Python: the parameters and their checks; the discretisation is in
:mod:`fipy_granular.numerics.kernel`.
"""

import math

from ..errors import ParameterError, check_positive, quote
from .mixture import check_angle

__all__ = ["FlowLaw", "LAWS", "SHEAR_RATE", "NEW_KEYS", "RANGES", "THIN_DEPTH", "flow_law",
           "thin_law_note"]

#: the flow laws a model accepts
LAWS = ("thin", "thick")

#: default shear rate of the thick law, in units of gamma = v / d.  With the package's
#: v = sqrt(g d) (README, "Laboratory units") gamma = sqrt(g/d), the scale of the velocity
#: gradient that BRdG take for thick surface flows; Makse, Cizeau and Stanley (PRE 58,
#: 3357) measured the linear profile in the thin cell.  At 1 the thick layer's mean speed
#: equals v at R = 2 d.  An order of magnitude, not a fit (docs/model.md, section 6.10).
SHEAR_RATE = 1.0

#: the keys a geometry may not carry yet (:meth:`FlowLaw.refuse_unsupported`), with the
#: per-cell state each needs (:attr:`FlowLaw.cell_states`)
NEW_KEYS = {"percolation_speed": "P1", "start_angle": "flowing"}

#: the ranges a law's scales must lie in, in the mixture's units (d, gamma, v): a run outside
#: them cannot finish or means nothing (a cap below a thousandth of a grain; a shear rate
#: a million times gamma's, whose step is a millionth of the thin law's).  A cap of any size
#: above is allowed: one that never binds is the paper's exchange through the law's kernels
RANGES = {"exchange_depth": (1e-3, math.inf, "grain sizes"),
          "shear_rate": (1e-3, 1e3, "units of gamma"),
          "percolation_speed": (1e-6, 1e6, "units of v")}

#: the thickest rolling layer, in grain sizes, that the thin law is used for without a note.
#: The paper's picture is a thin flow, a rolling layer of a few grains in which every grain
#: moves at v; the README's Makse rows reach 1.4 d and its Fan rows 4.5 d.  An order of
#: magnitude chosen for the note (docs/model.md, section 6.10), not a limit the model has.
THIN_DEPTH = 5.0


def thin_law_note(thickness, where):
    """A one-line note when the thin law runs a rolling layer thicker than :data:`THIN_DEPTH`.

    ``thickness`` is the steady rolling thickness in grain sizes that the feed needs at
    ``where`` (e.g. "the pour point": ``R = J / v`` there, docs/model.md, section 4.1);
    returns ``None`` when it is thin enough.
    """
    if not thickness > THIN_DEPTH:
        return None
    return (f"the feed needs a rolling layer about {thickness:.3g} grains thick at {where}, "
            f"past the thin-flow picture (a few grains, here up to {THIN_DEPTH:g}): the "
            "paper's thin law runs it as asked; [flow] law = \"thick\" is the thick-flow "
            "picture (docs/model.md, section 6.10)")


class FlowLaw:
    """The flow law of the rolling phase (docs/model.md, section 6.10).

    Parameters
    ----------
    law : {"thin", "thick"}
        ``"thin"``: every rolling grain moves at v (the paper's eq. dot_R);
        ``"thick"``: a linear velocity profile of constant shear rate, flux
        ``shear_rate R^2 / 2`` (BRdG's picture of thick flows).
    exchange_depth : float, optional
        The thickness l of the sublayer that exchanges grains with the static
        phase (model length units); the exchange ``Gamma = M (R_1, R_2 e)``
        is computed from ``R_a min(R, l) / R``.  ``None`` or ``inf``: the
        paper's exchange (the whole layer).
    shear_rate : float, optional
        The thick law's velocity gradient (model units, 1/time); default
        :data:`SHEAR_RATE` times the mixture's gamma (filled by the model).
        Not used by the thin law, which refuses it (a one-line ParameterError).
    stop_angle : float, optional
        Degrees; below it the rolling layer comes to rest at the rate
        ``gamma (stop_angle - theta) R``.  ``None``: no stopping.
    percolation_speed : float, optional
        The percolation velocity w_p of the small grains through the rolling
        layer (model units, length per time; configs: units of v): the
        percolated part ``P_1`` of ``R_1`` obeys ``dP_1/dt = w_p (R_1 - P_1) /
        R`` (carried with the small grains, fed unsorted at the pour point) and
        the screening is ``e = exp(-lambda P_1 / R)`` (docs/model.md, section
        6.10.1).  ``None``: the paper's instant screening.
    start_angle : float, optional
        Degrees, > ``stop_angle`` (which it needs): a static cell starts
        flowing where its downhill angle exceeds it, a flowing cell stops below
        ``stop_angle``; a static cell's rolling grains come to rest at
        ``gamma (start_angle - theta) R`` (section 6.10.2).  ``None``: no
        hysteresis.
    """

    def __init__(self, law="thin", exchange_depth=None, shear_rate=None, stop_angle=None,
                 percolation_speed=None, start_angle=None):
        if law not in LAWS:
            raise ParameterError(f"law = {quote(law)}: must be 'thin' or 'thick'")
        self.law = law
        if exchange_depth is None:
            exchange_depth = math.inf
        if isinstance(exchange_depth, bool) or not isinstance(exchange_depth, (int, float)):
            raise ParameterError(f"exchange_depth = {quote(exchange_depth)}: must be a number "
                                 "> 0 (absent: the paper's exchange)")
        exchange_depth = float(exchange_depth)
        if not exchange_depth > 0.0 or math.isnan(exchange_depth):
            raise ParameterError(f"exchange_depth = {quote(exchange_depth)}: must be > 0 "
                                 "(absent: the paper's exchange)")
        self.exchange_depth = exchange_depth
        self.shear_rate = None if shear_rate is None else check_positive("shear_rate",
                                                                         shear_rate)
        if shear_rate is not None and law == "thin":  # the thin law moves every grain at v
            raise ParameterError(f"shear_rate = {quote(shear_rate)}: law = 'thin' does not use "
                                 "it (every rolling grain moves at v); give law = 'thick' or "
                                 "leave shear_rate out")
        if stop_angle is not None:  # the mixture's check: degrees, not radians
            stop_angle = check_angle("stop_angle", stop_angle)
        self.stop_angle = stop_angle
        self.percolation_speed = None if percolation_speed is None else check_positive(
            "percolation_speed", percolation_speed)
        if start_angle is not None:
            start_angle = check_angle("start_angle", start_angle)
            if stop_angle is None:
                raise ParameterError(f"start_angle = {quote(start_angle)}: needs a stop_angle "
                                     "(the hysteresis runs between the two)")
            if not start_angle > stop_angle:
                raise ParameterError(f"start_angle = {quote(start_angle)}: must be > "
                                     f"stop_angle = {stop_angle:g}")
        self.start_angle = start_angle

    @property
    def thick(self):
        """True for the thick law (linear velocity profile)."""
        return self.law == "thick"

    @property
    def is_paper(self):
        """True when the law is the paper's: thin, no cap, no stopping, instant screening,
        no hysteresis (today's code path)."""
        return self.law == "thin" and math.isinf(self.exchange_depth) \
            and self.stop_angle is None and self.percolation_speed is None \
            and self.start_angle is None

    @property
    def cell_states(self):
        """Names of the per-cell state variables the law needs (checkpointed with the
        model): ``"P1"`` (finite-rate percolation), ``"flowing"`` (hysteresis)."""
        return tuple(name for key, name in NEW_KEYS.items() if getattr(self, key) is not None)

    def refuse_unsupported(self, where, supported=()):
        """Raise a one-line ParameterError naming the first of :data:`NEW_KEYS` that is set
        and not in ``supported``: how a geometry (``where``, e.g. "the cylinder") says it
        cannot carry a key yet."""
        for key in NEW_KEYS:
            value = getattr(self, key)
            if value is not None and key not in supported:
                raise ParameterError(f"{key} = {quote(value)}: {where} does not have it yet "
                                     "(the compiled steps of every geometry have; "
                                     "docs/model.md, section 6.10)")

    def check_ranges(self, grain_size=1.0, gamma=1.0, v=1.0):
        """A one-line ParameterError naming the first scale outside :data:`RANGES`, in the
        units of a mixture of grain size ``grain_size``, rate ``gamma`` and speed ``v``
        (the defaults: grain units, as a config gives them)."""
        scales = {"exchange_depth": grain_size, "shear_rate": gamma, "percolation_speed": v}
        for key, (lo, hi, unit) in RANGES.items():
            value = getattr(self, key)
            if value is None or math.isinf(value):
                continue
            if not lo <= value / scales[key] <= hi:
                shown = "" if scales[key] == 1.0 else f" ({value / scales[key]:.3g} {unit})"
                raise ParameterError(f"{key} = {quote(value)}{shown}: must lie in "
                                     f"[{lo:g}, {hi:g}] {unit}")

    def for_mixture(self, mixture):
        """The law a model of ``mixture`` runs: the default shear rate filled
        (:meth:`with_shear`) and every scale checked (:meth:`check_ranges`), so the Python
        API refuses what a config refuses."""
        law = self.with_shear(mixture.gamma)
        law.check_ranges(mixture.grain_size, mixture.gamma, mixture.v)
        return law

    def with_shear(self, gamma):
        """A copy with the default shear rate filled (``SHEAR_RATE gamma``)."""
        shear = SHEAR_RATE * gamma if self.shear_rate is None else self.shear_rate
        law = FlowLaw(self.law, self.exchange_depth, shear if self.thick else None,
                      self.stop_angle, self.percolation_speed, self.start_angle)
        law.shear_rate = shear  # the thin law's too: a number the kernels take, and ignore
        return law

    def steady_thickness(self, flux, v):
        """The rolling thickness that carries ``flux`` (volume per time and width).

        Thin: ``flux / v``; thick: ``sqrt(2 flux / shear_rate)`` (in the silo's
        steady filling ``flux = w x``, docs/model.md, sections 4.1 and 6.10).
        """
        if not self.thick:
            return flux / v
        if self.shear_rate is None:
            raise ParameterError("shear_rate: not filled (FlowLaw.with_shear)")
        return math.sqrt(2.0 * flux / self.shear_rate)

    def __repr__(self):
        return (f"FlowLaw(law={self.law!r}, exchange_depth={self.exchange_depth!r}, "
                f"shear_rate={self.shear_rate!r}, stop_angle={self.stop_angle!r}, "
                f"percolation_speed={self.percolation_speed!r}, "
                f"start_angle={self.start_angle!r})")

    def __eq__(self, other):
        return isinstance(other, FlowLaw) and repr(self) == repr(other)

    __hash__ = None


def flow_law(flow=None, law=None, exchange_depth=None, shear_rate=None, stop_angle=None,
             percolation_speed=None, start_angle=None):
    """The :class:`FlowLaw` of a model's arguments: ``flow=`` or the keywords, not both."""
    given = {k: v for k, v in dict(law=law, exchange_depth=exchange_depth,
                                   shear_rate=shear_rate, stop_angle=stop_angle,
                                   percolation_speed=percolation_speed,
                                   start_angle=start_angle).items()
             if v is not None}
    if flow is not None:
        if not isinstance(flow, FlowLaw):
            raise ParameterError(f"flow = {quote(flow)}: must be a fipy_granular FlowLaw")
        if given:
            key = next(iter(given))
            raise ParameterError(f"{key} = {quote(given[key])}: give it in flow= or as a "
                                 "keyword, not both")
        return flow
    return FlowLaw(**{"law": "thin", **given})
