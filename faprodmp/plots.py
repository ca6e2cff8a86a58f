"""Figures (matplotlib, Agg backend, PNG): the paper's Figure 3 and a replanning trace."""
from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_conditioning(model, conditioned, t_cond, T=None, demos=None, out=None, n_std: float = 2.0,
                      title: str | None = None):
    """Figure 3 of the FA-ProDMP paper: position and force distributions, conditioned over prior.

    Parameters
    ----------
    model, conditioned : FAProDMP
        Unconditioned and conditioned models.
    t_cond : float or array, s
        Conditioning time(s), marked with a vertical line.
    T : ndarray, shape (n_steps,), optional, s
        Plot grid; default 500 points over [t0, t0 + tau].
    demos : tuple (T_demo, Y_demo), optional
        Demonstrations drawn thin in grey.
    out : str or Path, optional
        PNG path (written if given).
    n_std : float, default 2
        Half-width of the bands in standard deviations.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    if T is None:
        T = np.linspace(model.t0_, model.t0_ + model.tau, 500)
    n_cols = max(model.n_pos, model.n_force)
    fig, axes = plt.subplots(2, n_cols, figsize=(3.6 * n_cols, 5.6), sharex=True, squeeze=False)
    mu0, sd0 = model.mean(T), model.std(T)
    mu1, sd1 = conditioned.mean(T), conditioned.std(T)
    rows = [("position", model.position_slice, model.position_names, "m", 1.0),
            ("force", model.force_slice, model.force_names, "N", 1.0)]
    for r, (kind, sl, names, unit, _) in enumerate(rows):
        for j, name in enumerate(names):
            ax = axes[r, j]
            d = sl.start + j
            if demos is not None:
                for y in demos[1]:
                    ax.plot(demos[0], y[:, d], color="0.75", lw=0.5)
            ax.fill_between(T, mu0[:, d] - n_std * sd0[:, d], mu0[:, d] + n_std * sd0[:, d],
                            color="tab:blue", alpha=0.2, label=f"prior ±{n_std:g}σ")
            ax.plot(T, mu0[:, d], color="tab:blue", lw=1.2, label="prior mean")
            ax.fill_between(T, mu1[:, d] - n_std * sd1[:, d], mu1[:, d] + n_std * sd1[:, d],
                            color="tab:red", alpha=0.25, label=f"conditioned ±{n_std:g}σ")
            ax.plot(T, mu1[:, d], color="tab:red", lw=1.2, label="conditioned mean")
            for tc in np.atleast_1d(t_cond):
                ax.axvline(tc, color="k", ls=":", lw=0.8)
            ax.set_title(f"{kind} {name}")
            ax.set_ylabel(unit)
            if r == 1:
                ax.set_xlabel("t [s]")
        for j in range(len(names), n_cols):
            axes[r, j].axis("off")
    axes[0, 0].legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if out is not None:
        from .io import savefig_atomic
        savefig_atomic(fig, out, dpi=110)
    return fig


def plot_replanning_trace(T, expected, measured, events=(), names=None, positions=None, out=None):
    """Expected and measured force per dim over time, with replanning events marked.

    Parameters
    ----------
    T : ndarray, shape (n_steps,), s
    expected, measured : ndarray, shape (n_steps, n_force), N
        Expected force of the plan in use at each step, and the measured force.
    events : sequence of ReplanEvent
    names : sequence of str, optional
    positions : ndarray, shape (n_steps, n_pos), optional, m
        Commanded positions, drawn in an extra row.
    out : str or Path, optional
        PNG path.
    """
    plt = _plt()
    expected, measured = np.asarray(expected), np.asarray(measured)
    F = expected.shape[1]
    names = names or [str(i) for i in range(F)]
    n_rows = F + (positions is not None)
    fig, axes = plt.subplots(n_rows, 1, figsize=(8, 2.0 * n_rows), sharex=True, squeeze=False)
    for j in range(F):
        ax = axes[j, 0]
        ax.plot(T, measured[:, j], color="k", lw=0.8, label="measured")
        ax.plot(T, expected[:, j], color="tab:red", lw=1.2, label="expected (plan)")
        for e in events:
            ax.axvline(e.t, color="tab:orange", lw=1.0 if j in e.dims else 0.4,
                       ls="-" if j in e.dims else ":")
        ax.set_ylabel(f"F {names[j]} [N]")
    if positions is not None:
        ax = axes[-1, 0]
        ax.plot(T, positions)
        for e in events:
            ax.axvline(e.t, color="tab:orange", lw=0.6)
        ax.set_ylabel("commanded [m]")
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 0].set_title(f"force-event replanning: {len(events)} event(s) (solid: conditioned dims)")
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    if out is not None:
        from .io import savefig_atomic
        savefig_atomic(fig, out, dpi=110)
    return fig
