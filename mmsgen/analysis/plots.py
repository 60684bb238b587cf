"""Figures of a run (the paper's Figs. 4-13) and of the eigenvalues against speed (Meijaard Fig. 3).

Every figure is drawn from the columns of a run's CSV, so `mmsgen plot OUT.csv` redraws them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..rotations import quat_to_R


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


MAX_CSV_BYTES = 1 << 30


def read_csv(path) -> dict:
    """The columns of a run's CSV: a regular file of at most a gigabyte (a device or FIFO is refused
    before it is read); a file that is not such a table is a FileProblem naming it."""
    import io
    from ..files import FileProblem, read_bounded
    text = read_bounded(path, MAX_CSV_BYTES).decode("utf-8", errors="replace")
    header = text.split("\n", 1)[0].strip().split(",")
    try:
        data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise FileProblem(path, f"not a table of numbers under a header line ({' '.join(str(exc).split())[:80]})") from None
    if data.shape[1] != len(header):
        raise FileProblem(path, f"{data.shape[1]} columns of numbers under a header of {len(header)} names")
    return {name: data[:, k] for k, name in enumerate(header)}


def contacts(cols) -> list:
    return [c[len("height_"):] for c in cols if c.startswith("height_")]


def ground_forces(cols, up, forward) -> dict:
    """Each contact's force in the ground frame: normal (along up), forward and left components."""
    up, forward = np.asarray(up, float), np.asarray(forward, float)
    left = np.cross(up, forward)
    out = {}
    names = contacts(cols)
    n = len(cols["t"])
    if sum(1 for c in cols if c.startswith("lambda")) != 3 * len(names):
        return out          # not all contacts are wheels with three rows
    for k, name in enumerate(names):
        F = np.zeros((n, 3))
        for i in range(n):
            R = quat_to_R([cols["quat_w"][i], cols["quat_x"][i], cols["quat_y"][i], cols["quat_z"][i]])
            lam = np.array([cols[f"lambda{3 * k + j + 1}"][i] for j in range(3)])
            F[i] = R @ lam
        out[f"N_{name}"], out[f"Fx_{name}"], out[f"Fy_{name}"] = F @ up, F @ forward, F @ left
        if f"{name}_hx" in cols:   # along the wheel's heading on the ground, and across it
            head = np.outer(cols[f"{name}_hx"], forward) + np.outer(cols[f"{name}_hy"], left)
            across = np.cross(up, head)
            out[f"Flong_{name}"] = np.einsum("ij,ij->i", F, head)
            out[f"Flat_{name}"] = np.einsum("ij,ij->i", F, across)
    return out


def _stacked(plt, t, cols, names, unit, path, title, references):
    """One panel per column against time, a dotted reference line where one is given; ``unit`` is
    one unit for all panels or a mapping per column."""
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.6 * len(names)), sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], names):
        ax.plot(t, cols[c], label=c)
        if references.get(c) is not None:
            ax.axhline(references[c], color="r", ls=":", label=f"standing value {references[c]:.4f}")
        ax.set_ylabel(f"{c} ({unit.get(c, '') if isinstance(unit, dict) else unit})")
        ax.legend(loc="upper right")
    axes[-1, 0].set_xlabel("time t (s)")
    fig.suptitle(title)
    return _save(plt, fig, path)


def _save(plt, fig, path):
    save_figure(fig, path)
    plt.close(fig)
    return path


def save_figure(fig, path, dpi=110):
    """A figure as PNG, rendered in memory and renamed into place (never written through a link)."""
    import io
    from ..files import atomic_write
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="png")
    atomic_write(path, buf.getvalue())


def run_figures(cols, out_dir, title="", standing=None, draw_every=0.5, rates=None, units=None) -> list:
    """Top view, rates, contact angles, normal forces and torques; returns the files written.

    ``rates``: the velocity columns to plot against time (the model's independent velocities, as
    written in the run's sidecar <name>.json), with their ``units``."""
    plt = _plt()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = cols["t"]
    names = contacts(cols)
    files = []

    fig, ax = plt.subplots(figsize=(8, 5))
    for name in names:
        if f"{name}_x" in cols:
            ax.plot(cols[f"{name}_x"], cols[f"{name}_y"], lw=1, label=f"{name} contact")
    step = max(1, int(round(draw_every / (t[1] - t[0])))) if len(t) > 1 else 1
    if len(names) >= 2 and f"{names[0]}_x" in cols:
        for i in range(0, len(t), step):
            xs = np.array([cols[f"{n}_x"][i] for n in names])
            ys = np.array([cols[f"{n}_y"][i] for n in names])
            ax.plot(xs[0], ys[0], "ko", ms=3)              # the first contact, for the heading
            if len(names) > 2:       # the support polygon: the contacts in turn around their centre
                order = np.argsort(np.arctan2(ys - ys.mean(), xs - xs.mean()))
                xs, ys = np.append(xs[order], xs[order[0]]), np.append(ys[order], ys[order[0]])
            ax.plot(xs, ys, "k-", lw=2.5, alpha=0.6)
    ax.set_xlabel("x: ground forward axis (m)")
    ax.set_ylabel("y: ground left axis (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title(f"{title}: top view, the vehicle drawn every {draw_every:g} s (paper Figs. 4, 9)")
    files.append(_save(plt, fig, out_dir / "top_view.png"))

    rate_cols = [c for c in (rates or []) if c in cols]
    if rate_cols:
        files.append(_stacked(plt, t, cols, rate_cols, units or {}, out_dir / "rates.png",
                              f"{title}: the independent velocities (paper Figs. 5, 10)", {}))

    psi = [c for c in cols if c.startswith("psi")]
    if psi:
        files.append(_stacked(plt, t, cols, psi, "rad", out_dir / "contact_angles.png",
                              f"{title}: angular position of the contact points on the tyres (paper Figs. 6, 7, 13)",
                              standing or {}))

    normals = [f"N_{n}" for n in names if f"N_{n}" in cols]
    if normals:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for c in normals:
            ax.plot(t, cols[c], label=f"{c[2:]}: along the ground normal")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("normal force (N)")
        ax.legend(loc="best")
        ax.set_title(f"{title}: normal contact forces (paper Fig. 8: the rear wheel's, lambda4)")
        files.append(_save(plt, fig, out_dir / "normal_forces.png"))

    taus = [c for c in cols if c.startswith("tau_") and np.any(cols[c] != 0)]
    if taus:
        files.append(_stacked(plt, t, cols, taus, "N m", out_dir / "torques.png",
                              f"{title}: joint torques (paper Figs. 11, 12)", {}))
    return files


def eigen_figure(speeds, evs, ranges, path, title="eigenvalues against speed", speed_name="speed"):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5))
    E = np.array([list(ev) + [np.nan] * (max(len(e) for e in evs) - len(ev)) for ev in evs])
    for k in range(E.shape[1]):
        ax.plot(speeds, E[:, k].real, "k.", ms=3, label="real part" if k == 0 else None)
        ax.plot(speeds, np.abs(E[:, k].imag), ".", color="C0", ms=3, label="|imaginary part|" if k == 0 else None)
    for a, b in ranges:
        ax.axvspan(a, b, color="C2", alpha=0.2, label=f"stable {a:.4f} < v < {b:.4f} m/s")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_ylim(-10, 10)
    ax.set_xlabel(f"{speed_name} (m/s)")
    ax.set_ylabel("eigenvalue (1/s)")
    ax.legend(loc="lower left")
    ax.set_title(title)
    _save(plt, fig, path)


def sweep_figure(axes, values, path, label, title=""):
    """A sweep's value per grid point: a heat-map over two swept parameters, a curve over one.
    ``axes`` is [(name, grid values)], ``values`` the values in grid-index order (last axis fastest)."""
    plt = _plt()
    v = np.array([np.nan if x is None else float(x) for x in values])
    if len(axes) == 1:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        ax.plot(axes[0][1], v, "k.-")
        ax.set_xlabel(axes[0][0])
        ax.set_ylabel(label)
    elif len(axes) == 2:
        (xn, xv), (yn, yv) = axes
        grid = v.reshape(len(xv), len(yv)).T          # rows: the second parameter
        fig, ax = plt.subplots(figsize=(7, 5.5))

        def edges(c):
            c = np.asarray(c, float)
            if len(c) == 1:
                return np.array([c[0] - 0.5, c[0] + 0.5])
            mid = 0.5 * (c[1:] + c[:-1])
            return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
        mesh = ax.pcolormesh(edges(xv), edges(yv), np.ma.masked_invalid(grid), cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(xn)
        ax.set_ylabel(yn)
    else:
        raise ValueError("a sweep figure needs one or two swept parameters")
    ax.set_title(title)
    return _save(plt, fig, path)
