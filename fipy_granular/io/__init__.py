"""Writers called by the loop: ParaView series and checkpoints."""

from .checkpoint import load_checkpoint, save_checkpoint
from .vtk import VTKSeries, read_pvd

__all__ = ["VTKSeries", "read_pvd", "save_checkpoint", "load_checkpoint"]
