"""The bytes of a drum's arrays, frames and checkpoints: one count for its config's estimate
(:func:`.schema.sizes`) and its model's memory check (:class:`.model.Drum`)."""

__all__ = ["bed_sizes"]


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
