"""Pictures of a cylindrical silo: the deposit in the (r, z) section and radial profiles.

Lengths in grain sizes ``d = v / gamma``; the feed ``(Q_1, Q_2)`` in units of
``v d^2`` (volume per unit time).  The axis is at r = 0; the spout region
``r < r_s`` (not modelled: the feed enters at ``r_s``) is hatched.  Each
function writes the picture to ``path`` and returns the (closed) Figure.
"""

import numpy as np

from .plotting import _plt, species_names

__all__ = ["deposit_figure", "radial_profiles_figure", "cylinder_title"]


def cylinder_title(model, first=None):
    """Title lines: ``first`` (default the mixture's label), then lambda, feed, r_s, r_w."""
    mix = model.mixture
    d = mix.grain_size
    q1, q2 = (q / (mix.v * d * d) for q in model.feed)
    head = first or mix.label or "mixture"
    return (f"{head}\nlambda = {mix.lam:g}, feed Q1 = {q1:.4g}, Q2 = {q2:.4g} v d^2, "
            f"r_s = {model.spout_radius / d:.3g} d, r_w = {model.radius / d:.4g} d")


def deposit_figure(model, path, title=None):
    """The laid phi_1 in the (r, z) section, the axis at r = 0; returns the Figure."""
    plt = _plt()
    from matplotlib.colors import ListedColormap
    mix = model.mixture
    d = mix.grain_size
    dep = model.deposit
    f = dep.fields()
    occupied = np.nan_to_num(f["fill"]) > 0.5
    phi = np.where(occupied, f["phi1"], np.nan)
    top = float(np.max(model.h)) / d
    rw = model.radius / d
    fig, ax = plt.subplots(figsize=(7.5, 7.5 * min(max(top / rw, 0.4), 1.2) + 1.0))
    ext = [model.spout_radius / d, rw, 0, dep.height / d]
    im = ax.imshow(phi, origin="lower", extent=ext, cmap="coolwarm", vmin=0.0, vmax=1.0,
                   interpolation="nearest", aspect="equal")
    floor = np.where(np.isnan(f["fill"]), 1.0, np.nan)
    ax.imshow(floor, origin="lower", extent=ext, cmap=ListedColormap(["0.55"]),
              interpolation="nearest", aspect="equal")
    ax.axvspan(0.0, model.spout_radius / d, color="0.85", hatch="//", lw=0,
               label="spout (not modelled)")
    ax.axvline(0.0, color="k", lw=1.0, ls="-.")
    ax.plot(model.r / d, model.h / d, color="k", lw=0.8, label="static surface")
    ax.set_xlim(0.0, rw)
    ax.set_ylim(0, min(dep.height / d, top * 1.08 + 1))
    ax.set_xlabel("r / d  (axis at 0, wall at r_w)")
    ax.set_ylabel("z / d")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{cylinder_title(model, title)}\nt = {model.t * mix.gamma:.4g} / gamma",
                 fontsize=9)
    s1, s2 = species_names(mix)
    cb = fig.colorbar(im, ax=ax, shrink=0.8)
    cb.set_label(rf"$\phi_1$: 1 = {s1}, 0 = {s2}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig


def radial_profiles_figure(model, path, heights=None, steady=True):
    """Laid phi_1 against r at several heights, with the exact steady profile; the Figure.

    ``heights`` (lengths) default to 5 levels between 10% and 90% of the lowest
    static surface.  ``steady`` adds
    :func:`~fipy_granular.steady_cylindrical.steady_fill_cylindrical` (exact)
    for the run's feed composition, the profile a non-layering run tends to.
    """
    plt = _plt()
    mix = model.mixture
    d = mix.grain_size
    dep = model.deposit
    f = dep.fields()
    low = float(np.min(model.h))
    if heights is None:
        heights = np.linspace(0.1, 0.9, 5) * low
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    cmap = plt.get_cmap("viridis")
    for k, z in enumerate(heights):
        j = min(max(int(z / dep.dz), 0), dep.nz - 1)
        full = np.nan_to_num(f["fill"][j]) > 0.5
        colour = cmap(k / max(len(heights) - 1, 1))
        ax.plot(model.r[full] / d, f["phi1"][j][full], "-", color=colour,
                label=f"laid at z = {(j + 0.5) * dep.dz / d:.3g} d")
    if steady:
        from .steady_cylindrical import steady_fill_cylindrical
        q1, q2 = model.feed
        try:
            prof = steady_fill_cylindrical(mix, model.radius, q1 / (q1 + q2), r=model.r,
                                           spout_radius=model.spout_radius)
            ax.plot(model.r / d, prof.phi1, "k:", label="steady filling (exact)")
        except (ArithmeticError, RuntimeError, ValueError) as exc:
            ax.plot([], [], " ", label=f"steady profile not computed ({type(exc).__name__})")
    ax.axvspan(0.0, model.spout_radius / d, color="0.85", hatch="//", lw=0)
    ax.set_xlim(0.0, model.radius / d)
    ax.set_ylim(-0.02, 1.02)
    s1, _ = species_names(mix)
    ax.set_xlabel("r / d  (axis at 0, wall at r_w)")
    ax.set_ylabel(rf"$\phi_1$ ({s1})")
    ax.legend(fontsize=7)
    ax.set_title(f"{cylinder_title(model)}\nt = {model.t * mix.gamma:.4g} / gamma", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig
