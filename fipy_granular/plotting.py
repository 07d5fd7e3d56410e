"""Pictures of a run: the deposit in the cross-section and the surface profiles."""

import math

import numpy as np

__all__ = ["deposit_figure", "profiles_figure", "steady_figure"]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def deposit_figure(silo, path, title=None):
    """The deposit's phi_1 in the cross-section, axes in grain sizes, floor in grey."""
    plt = _plt()
    from matplotlib.colors import ListedColormap
    d = silo.mixture.grain_size
    dep = silo.deposit
    f = dep.fields()
    occupied = np.nan_to_num(f["fill"]) > 0.5
    phi = np.where(occupied, f["phi1"], np.nan)
    top = float(np.max(silo.h)) / d
    fig, ax = plt.subplots(figsize=(7.5, 7.5 * min(max(top / (dep.length / d), 0.4), 1.2) + 0.8))
    ext = [0, dep.length / d, 0, dep.height / d]
    im = ax.imshow(phi, origin="lower", extent=ext, cmap="coolwarm", vmin=0.0, vmax=1.0,
                   interpolation="nearest", aspect="equal")
    floor = np.where(np.isnan(f["fill"]), 1.0, np.nan)
    ax.imshow(floor, origin="lower", extent=ext, cmap=ListedColormap(["0.55"]),
              interpolation="nearest", aspect="equal")
    ax.plot(silo.x / d, silo.h / d, color="k", lw=0.8, label="static surface")
    ax.set_ylim(0, min(dep.height / d, top * 1.08 + 1))
    ax.set_xlabel("x / d  (wall at 0, pour point at L)")
    ax.set_ylabel("height / d")
    label = silo.mixture.label or "mixture"
    ax.set_title(title or f"{label}\nt = {silo.t * silo.mixture.gamma:.4g} / gamma", fontsize=9)
    cb = fig.colorbar(im, ax=ax, shrink=0.8)
    cb.set_label(r"$\phi_1$ (volume fraction of species 1)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def profiles_figure(silo, path):
    """h, R_1, R_2, phi_1 along the slope against the steady filling (exact form)."""
    plt = _plt()
    from .steady import steady_fill
    d = silo.mixture.grain_size
    J1, J2 = silo.feed
    steady = steady_fill(silo.mixture, silo.length, J1 / (J1 + J2), x=silo.x, flux=J1 + J2)
    x = silo.x / d
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    ax = axes[0]
    ax.plot(x, silo.h / d, "k-", label="h (run)")
    # steady shape: integrate tan(theta) from the pour point down, matched there
    tan = np.tan(np.clip(steady.theta, -1.4, 1.4))
    shape = silo.h[-1] - np.concatenate([np.cumsum((tan[1:] + tan[:-1])[::-1] * 0.5 * silo.dx)[::-1],
                                         [0.0]])
    ax.plot(x, shape / d, "k:", label="steady shape, matched at the pour point")
    ax.set_ylabel("h / d")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(x, silo.R1 / d, "C3-", label=r"$R_1$ (run)")
    ax.plot(x, silo.R2 / d, "C0-", label=r"$R_2$ (run)")
    ax.plot(x, steady.R1 / d, "C3:", label=r"$R_1$ steady")
    ax.plot(x, steady.R2 / d, "C0:", label=r"$R_2$ steady")
    ax.set_ylabel("R / d")
    ax.legend(fontsize=8, ncol=2)
    ax = axes[2]
    ax.plot(x, silo.phi1, "k-", label=r"$\phi_1$ at the surface (run)")
    ax.plot(x, steady.phi1, "k:", label=r"$\phi_1$ steady (exact)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel(r"$\phi_1$")
    ax.set_xlabel("x / d")
    ax.legend(fontsize=8)
    fig.suptitle(f"surface at t = {silo.t * silo.mixture.gamma:.4g} / gamma", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def steady_figure(profile, path, fit=None, title=None):
    """phi_1, phi_2 of a steady profile against x/L; optionally the fit of eq. fit."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    xl = profile.x / profile.length
    ax.plot(xl, profile.phi1, "C3-", label=r"$\phi_1$")
    ax.plot(xl, profile.phi2, "C0-", label=r"$\phi_2$")
    ax.plot(xl, profile.f, "C3--", lw=0.8, label=r"$R_1/R$")
    if fit is not None:
        eta, A, ratio, x_max = fit
        sel = profile.x <= x_max
        ax.plot(xl[sel], ratio * A * profile.x[sel] ** eta, "k:",
                label=rf"fit, eq. (fit): $\eta$ = {eta:.3f}")
    ax.set_xlabel("x / L")
    ax.set_ylabel("volume fraction")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    ax.set_title(title or (profile.mixture.label or "steady filling"), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
