"""The drum's sizes: the ranges of its keys (one rule for its config's resolver,
:func:`.schema.resolve`, and its model's constructor, :class:`.model.Drum`; the shared
ones in :mod:`fipy_granular.config.base`), and the bytes of its arrays, frames and
checkpoints (one count for its config's estimate, :func:`.schema.sizes`, and its model's
memory check)."""

import math

from ...config.base import Range

__all__ = ["bed_sizes", "default_surface_cells", "RADIUS", "FILL", "OMEGA", "CELLS", "ROTATIONS", "OMEGA_UNITS",
           "INITIAL"]

#: the radius R of the disk, grain sizes (the model's: lengths of the mixture)
RADIUS = Range(4, 10**4, "grain sizes", "length", low_open=True)
#: the area fraction of the disk holding grains
FILL = Range(0.05, 0.95)
#: the angular speed, units of gamma (the model's: 1/time of the mixture)
OMEGA = Range(0, 1.0, kind="rate", low_open=True)
#: the config's word on omega's units (a quantity string)
OMEGA_UNITS = 'units of gamma; a rotation rate is a quantity with [units], e.g. omega = "2 rpm"'
#: phi_1 of the bed at t = 0 (a number; the model also takes a function of the position)
INITIAL = Range(0, 1)
#: the surface cells along the chord
CELLS = Range(8, 10**6, count=True)
#: the turns of a run
ROTATIONS = Range(0, 1e5, low_open=True)


def default_surface_cells(radius, grain_size=1.0):
    """The default surface cells of a drum of ``radius``: 2 per grain size of the radius,
    ``2 ceil(R / d)`` (``R / d`` rounded to 9 digits first), the one rule of the config
    (grain units) and of ``fg.Drum(..., n=None)`` (the mixture's units)."""
    return 2 * int(math.ceil(round(float(radius) / float(grain_size), 9)))


def bed_sizes(n, n_rho, n_phi, states=0, frames=0, vtk=False):
    """Cells and bytes of a drum of ``n`` surface cells and ``n_rho x n_phi`` bed cells,
    with ``states`` per-cell states of its flow law, ``frames`` frames (written when
    ``vtk``): ``cells``, ``memory_bytes``, ``frame_bytes``, ``checkpoint_bytes``,
    ``disk_bytes`` (float64 arrays, :mod:`.checkpoint` and :mod:`.output`)."""
    cells = n_rho * n_phi
    frame = 4 * 8 * cells + 8 * 8 * n + 4096
    checkpoint = 2 * 8 * cells + (6 + states) * 8 * n + 4096
    memory = 12 * 8 * cells + 40 * 8 * n + frame + checkpoint
    return dict(n=n, n_rho=n_rho, n_phi=n_phi, cells=cells, memory_bytes=memory,
                frame_bytes=frame, checkpoint_bytes=checkpoint, frames=frames,
                disk_bytes=2 * checkpoint + ((frames + 1) * frame if vtk else 0))
