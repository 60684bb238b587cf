"""Figures of a run (the paper's Figs. 4-13) and of the eigenvalues against speed (Meijaard Fig. 3).

Every figure is drawn from the columns of a run's CSV, so `mmsgen plot OUT.csv` redraws them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mmsgen.runtime.tables import contacts


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _stacked(plt, t, cols, names, unit, path, title, references, labels=None):
    """One panel per column against time, a dotted reference line where one is given; ``unit`` is
    one unit for all panels or a mapping per column, ``labels`` the physical name of each column
    (the axis reads 'roll rate Omega0y (rad/s)'). A legend only where a panel has a reference
    line, outside the axes, so that it never covers the curve."""
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.6 * len(names)), sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], names):
        ax.plot(t, cols[c], label=c)
        name = f"{labels[c]} {c}" if labels and labels.get(c) else c
        ax.set_ylabel(f"{name} ({unit.get(c, '') if isinstance(unit, dict) else unit})")
        if references.get(c) is not None:
            ax.axhline(references[c], color="r", ls=":", label=f"standing value {references[c]:.4f}")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axes[-1, 0].set_xlabel("time t (s)")
    fig.suptitle(title)
    return _save(plt, fig, path)


def _vehicle_size(cols, names) -> float:
    """The span of the contacts at the start: a bicycle's wheelbase, a robot's track."""
    xs = np.array([cols[f"{n}_x"][0] for n in names])
    ys = np.array([cols[f"{n}_y"][0] for n in names])
    return float(np.hypot(xs - xs.mean(), ys - ys.mean()).max() * 2)


def _vehicle_scale(size: float, extent: float) -> float:
    """How much the vehicle's outline is enlarged in a top view: 1 while it spans at least 6% of the
    view, else the round factor (2, 5, 10, 20, ...) that makes it so."""
    if size <= 0 or size >= 0.06 * extent:
        return 1.0
    need = 0.06 * extent / size
    k = 1.0
    while k < need:
        k *= 2.5 if str(k)[0] == "2" else 2.0
    return k


def _widest_parting(cols, paths) -> int:
    """The sample where the contacts' points lie farthest apart across the first path's heading
    (in a turn, where the front contact runs outside the rear one)."""
    x0, y0 = cols[f"{paths[0]}_x"], cols[f"{paths[0]}_y"]
    hx, hy = np.gradient(x0), np.gradient(y0)
    norm = np.hypot(hx, hy)
    norm[norm == 0] = 1.0
    across = np.zeros(len(x0))
    for n in paths[1:]:
        dx, dy = cols[f"{n}_x"] - x0, cols[f"{n}_y"] - y0
        across = np.maximum(across, np.abs(dx * hy - dy * hx) / norm)
    return int(np.argmax(across))


def _top_view(ax, cols, paths, t, draw_every, scale, legend=True):
    """Each contact's path in its own colour and line style, where it ends marked, and the vehicle
    (the segment or polygon of its contacts, the first one marked for the heading) every
    ``draw_every`` seconds, ``scale`` times enlarged about its centre."""
    styles = ["-", "--", "-.", ":"]
    for k, name in enumerate(paths):
        x, y = cols[f"{name}_x"], cols[f"{name}_y"]
        ax.plot(x, y, styles[k % len(styles)], color=f"C{k}", lw=1.4, label=f"{name} contact path", zorder=3)
        ax.plot(x[-1], y[-1], "o", color=f"C{k}", ms=5, zorder=4)
    if len(paths) >= 2:
        step = max(1, int(round(draw_every / (t[1] - t[0])))) if len(t) > 1 else 1
        drawn = f"the vehicle every {draw_every:g} s" + ("" if scale == 1 else f", drawn {scale:g}x enlarged")
        for i in range(0, len(t), step):
            xs = np.array([cols[f"{n}_x"][i] for n in paths])
            ys = np.array([cols[f"{n}_y"][i] for n in paths])
            cx, cy = xs.mean(), ys.mean()
            xs, ys = cx + scale * (xs - cx), cy + scale * (ys - cy)
            if len(paths) > 2:       # the support polygon: the contacts in turn around their centre
                order = np.argsort(np.arctan2(ys - cy, xs - cx))
                xs, ys = np.append(xs[order], xs[order[0]]), np.append(ys[order], ys[order[0]])
            ax.plot(xs, ys, "o-", color="0.25", lw=3, ms=3, alpha=0.55, solid_capstyle="round",
                    label=drawn if i == 0 else None, zorder=5)
            ax.plot(xs[0], ys[0], "k^", ms=5, label="its first contact (the heading)" if i == 0 else None, zorder=6)
    ax.set_xlabel("x: ground forward axis (m)")
    ax.set_ylabel("y: ground left axis (m)")
    ax.set_aspect("equal", adjustable="datalim")
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.13), fontsize="small", ncol=2)


def _save(plt, fig, path):
    save_figure(fig, path)
    plt.close(fig)
    return path


def save_figure(fig, path, dpi=110):
    """A figure as PNG, rendered in memory and renamed into place (never written through a link)."""
    import io
    from mmsgen.core.files import atomic_write
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="png")
    atomic_write(path, buf.getvalue())


def run_figures(cols, out_dir, title="", standing=None, draw_every=0.5, rates=None, units=None,
                labels=None, paper=False) -> list:
    """Top view, rates, contact angles, normal forces and torques; returns the files written.

    ``rates``: the velocity columns to plot against time (the model's independent velocities, as
    written in the run's sidecar <name>.json), with their ``units`` and physical ``labels``.
    ``paper``: the titles cite the paper's figures (the demo's runs of the paper's experiments)."""
    def cite(text):
        return f" (paper {text})" if paper else ""
    plt = _plt()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = cols["t"]
    names = contacts(cols)
    files = []

    paths = [n for n in names if f"{n}_x" in cols]
    extent, scale = 1.0, 1.0
    if len(paths) >= 2:
        allx = np.concatenate([cols[f"{n}_x"] for n in paths])
        ally = np.concatenate([cols[f"{n}_y"] for n in paths])
        extent = max(float(np.ptp(allx)), float(np.ptp(ally)), 1e-9)
        size = _vehicle_size(cols, paths)
        scale = _vehicle_scale(size, extent)
    if scale > 1:       # the whole run, the vehicle enlarged; beside it, where the paths part most, at scale
        fig, (ax, zoom) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [3, 2]})
    else:
        fig, ax = plt.subplots(figsize=(9, 5.5))
        zoom = None
    _top_view(ax, cols, paths, t, draw_every, scale)
    ax.set_title(f"{title}: top view{cite('Figs. 4, 9')}")
    if zoom is not None:
        i = _widest_parting(cols, paths)
        _top_view(zoom, cols, paths, t, draw_every, 1.0, legend=False)
        cx, cy = np.mean([cols[f"{n}_x"][i] for n in paths]), np.mean([cols[f"{n}_y"][i] for n in paths])
        half = 2.0 * size
        zoom.set_aspect("equal", adjustable="box")
        zoom.set_xlim(cx - half, cx + half)
        zoom.set_ylim(cy - half, cy + half)
        zoom.set_title(f"at true scale around t = {t[i]:.2f} s, where the paths part most")
        ax.add_patch(plt.Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ls=":", color="grey"))
    files.append(_save(plt, fig, out_dir / "top_view.png"))

    rate_cols = [c for c in (rates or []) if c in cols]
    if rate_cols:
        files.append(_stacked(plt, t, cols, rate_cols, units or {}, out_dir / "rates.png",
                              f"{title}: the independent velocities{cite('Figs. 5, 10')}", {}, labels))

    psi = [c for c in cols if c.startswith("psi")]
    if psi:
        files.append(_stacked(plt, t, cols, psi, "rad", out_dir / "contact_angles.png",
                              f"{title}: angular position of the contact points on the tyres{cite('Figs. 6, 7, 13')}",
                              standing or {}, labels))

    # a run's table (mmsgen run) names them N_<contact>, simulate's normal_<contact>
    normals = [(n, f"N_{n}" if f"N_{n}" in cols else f"normal_{n}") for n in names
               if f"N_{n}" in cols or f"normal_{n}" in cols]
    if normals:
        fig, ax = plt.subplots(figsize=(9, 3.8))
        for n, c in normals:
            ax.plot(t, cols[c], label=f"{n}: along the ground normal")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("normal force (N)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
        ax.set_title(f"{title}: normal contact forces{cite('Fig. 8, the rear wheel: lambda4')}",
                     loc="left", fontsize="medium")
        files.append(_save(plt, fig, out_dir / "normal_forces.png"))

    taus = [c for c in cols if c.startswith("tau_") and np.any(cols[c] != 0)]
    if taus:
        files.append(_stacked(plt, t, cols, taus, "N m", out_dir / "torques.png",
                              f"{title}: joint torques{cite('Figs. 11, 12')}", {}))
    return files


def eigen_figure(speeds, evs, ranges, path, title="eigenvalues against speed", speed_name="speed"):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5.5))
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
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize="small")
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
