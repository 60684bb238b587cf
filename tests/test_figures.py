"""Figures a reader can use: a physical name and a unit on every axis, contact paths that can be
told apart, the vehicle visible at any scale, and legends that never cover the data. Checked on
the matplotlib figures themselves (the renderer's own extents), for the paper's 50 m turn."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from mmsgen import api
from mmsgen.analysis import plots
from mmsgen.runtime.tables import read_csv

ROOT = Path(__file__).resolve().parents[1]
UNIT = re.compile(r"\([^()]+\)$")


@pytest.fixture(scope="module")
def turn(tmp_path_factory):
    out = tmp_path_factory.mktemp("turn")
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "run", str(ROOT / "scenarios" / "turn.yaml"), "-o",
                          str(out), "--no-plots", "-q"], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return read_csv(out / "turn.csv"), api.read_run_description(out / "turn.csv")


@pytest.fixture
def figures(monkeypatch, tmp_path, turn):
    """run_figures on the turn, with every figure kept (name -> Figure) instead of only saved."""
    kept = {}

    def keep(plt, fig, path):
        fig.canvas.draw()
        kept[Path(path).stem] = fig
        return path
    monkeypatch.setattr(plots, "_save", keep)
    cols, description = turn
    plots.run_figures(cols, tmp_path, title="turn", rates=description["velocities"], units=description["units"],
                      labels=description["labels"], standing={k: float(cols[k][0]) for k in cols if k.startswith("psi")})
    yield kept
    import matplotlib.pyplot as plt
    for fig in kept.values():            # kept, not saved: closed here, or pyplot holds them all
        plt.close(fig)


def test_every_axis_has_a_name_and_a_unit(figures, turn):
    assert set(figures) == {"top_view", "rates", "contact_angles", "normal_forces", "torques"}
    labels = turn[1]["labels"]
    for name, fig in figures.items():
        for ax in fig.axes:
            assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
            # stacked panels share the time axis, labelled once at the bottom
            shared = [a for a in ax.get_shared_x_axes().get_siblings(ax)]
            assert any(UNIT.search(a.get_xlabel()) for a in shared), (name, ax.get_xlabel())
    # the rates and contact angles carry their physical names, not the internal ones alone
    rate_labels = [ax.get_ylabel() for ax in figures["rates"].axes]
    assert rate_labels[0].startswith("forward speed V0y") and rate_labels[1].startswith("roll rate Omega0y")
    for ax, psi in zip(figures["contact_angles"].axes, ("psi2", "psi3")):
        assert ax.get_ylabel() == f"{labels[psi]} {psi} (rad)"


def test_legends_never_cover_the_data(figures):
    for name, fig in figures.items():
        renderer = fig.canvas.get_renderer()
        boxes = [ax.get_window_extent(renderer) for ax in fig.axes]
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is None:
                continue
            box = legend.get_window_extent(renderer)
            for other in boxes:
                assert not box.overlaps(other), name


def test_contact_paths_are_distinct_and_the_vehicle_is_visible_at_50_m(figures, turn):
    cols = turn[0]
    assert max(cols["front_y"]) - min(cols["front_y"]) > 40          # the paper's turn spans about 50 m
    main, zoom = figures["top_view"].axes
    paths = [line for line in main.get_lines() if "contact path" in str(line.get_label())]
    assert len(paths) == 2
    assert len({(line.get_color(), line.get_linestyle()) for line in paths}) == 2
    legend = [t.get_text() for t in main.get_legend().get_texts()]
    assert any("enlarged" in t for t in legend)                       # the outline scaled up, and said so
    # beside it, a window at true scale where the two paths part most: both visibly apart in it
    x0, x1 = zoom.get_xlim()
    assert x1 - x0 < 10 and "true scale" in zoom.get_title()


def test_titles_fit_their_figure_and_cite_the_paper_only_for_its_experiments(figures, turn, monkeypatch, tmp_path):
    """Issue 36, item 7: a run of any model gets no '(paper Figs. ...)'; every title lies inside its
    image (the forces title lost its first letter); the demo's runs of the paper's experiments cite it."""
    for name, fig in figures.items():
        renderer = fig.canvas.get_renderer()
        whole = fig.bbox
        for ax in fig.axes:
            for text in (ax.title, ax._left_title, ax._right_title):
                if text.get_text():
                    assert "paper" not in text.get_text(), (name, text.get_text())
                    box = text.get_window_extent(renderer)
                    assert box.x0 >= whole.x0 - 0.5 and box.x1 <= whole.x1 + 0.5, (name, text.get_text())
    kept = {}
    monkeypatch.setattr(plots, "_save", lambda plt, fig, path: kept.setdefault(Path(path).stem, fig) and path)
    cols, description = turn
    plots.run_figures(cols, tmp_path, title="turn", rates=description["velocities"], paper=True)
    assert "(paper Figs. 4, 9)" in kept["top_view"].axes[0].get_title()
    import matplotlib.pyplot as plt
    for fig in kept.values():
        plt.close(fig)


def test_a_simulate_table_gets_its_normal_forces_figure(tmp_path):
    """Issue 36, item 1: `simulate` writes normal_<contact> columns (a scenario run N_<contact>); both
    get the forces figure."""
    out = tmp_path / "free.csv"
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "simulate", str(ROOT / "models" / "bicycle_benchmark.yaml"),
                          "--duration", "1", "--dt", "0.01", "-i", "V0y=4.6", "-o", str(out), "-q"],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    cols = read_csv(out)
    assert "normal_front" in cols and "N_front" not in cols
    files = plots.run_figures(cols, tmp_path / "fig", title="free")
    assert tmp_path / "fig" / "normal_forces.png" in files
