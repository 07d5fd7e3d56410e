"""The short way to drive a model: ``Silo.run``, ``Drum.run``, ``Discharge.run`` and their kin.

It makes a :class:`~fipy_granular.run.controller.Controller` for the frame times asked and
checks them against the configs' limits first (``run.duration``'s range from the model's
time, at most ``run.frames``' limit of frames: :data:`fipy_granular.config.base.LIMITS`).
"""


from ..config.base import DURATION, LIMITS
from ..errors import ParameterError, _is_bool, check_finite, quote
from .controller import Controller, frame_times

__all__ = ["run_to"]


def run_to(model, until, every=None, write=None, progress=None, on_frame=None):
    """The short way to drive a model to ``until``: what ``Silo.run`` and its kin do.

    Frames at whole multiples of ``every`` (default ``until / 20``) and at
    ``until``; ``write(model)`` at each frame (the start included),
    ``on_frame(model)`` at each frame after the start, ``progress(model)``
    between chunks.  Returns ``model``.
    """
    until = check_finite("until", until)
    if until < model.t:
        raise ParameterError(f"until = {quote(until)}: before the current time {model.t:g}")
    mixture = getattr(model, "mixture", None)
    if mixture is not None:  # nothing to run (until = t) is refused as run.duration = 0 is
        DURATION.check("until", until - model.t, mixture, shown=until,
                       what=f"the time from t = {model.t:g} ")
    elif until == model.t:
        return model
    if every is None:
        every = until / 20 or until  # until / 20 underflows to 0 for until = 5e-324
    elif _is_bool(every) or not (check_finite("every", every) > 0):
        raise ParameterError(f"every = {quote(every)}: must be > 0")
    every = float(every)
    frames = (until - model.t) / every if every > 0 else 0.0
    if frames > LIMITS["frames"]:
        raise ParameterError(f"every = {quote(every)}: {frames:.3g} frames from t = "
                             f"{model.t:g} to until = {until:g}, more than {LIMITS['frames']}")
    ctl = Controller(model, frame_times(until, every=every, start=model.t))
    if write is not None:
        ctl.add_frame_handler(lambda m, k: write(m))
    if on_frame is not None:
        ctl.add_frame_handler(lambda m, k: on_frame(m) if k > 0 else None)
    if progress is not None:
        ctl.add_wall_handler(progress, 0.0)
    ctl.run()
    return model
