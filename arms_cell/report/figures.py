"""The report's figures (matplotlib, Agg canvas: no display needed), one column per run.

Each function draws what the runs hold and returns the PNG written, or None when no run has
anything for it.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from arms_cell.interfaces import topics
from arms_cell.report.camera_frames import camera_frames
from arms_cell.report.data import Passage, Run

DPI = 100
COLUMN_WIDTH = 6.2  # inches per run
MM = 1e3
LINES_SHOWN = 5  # camera lines drawn one by one during a passage (the others: the envelope only)
PLANNED, KNIFE, BEFORE, DURING = "tab:blue", "tab:red", "black", "tab:orange"
_PASSAGE_COLORS = matplotlib.colormaps["tab10"]


def passage_color(number: int) -> tuple[float, float, float, float]:
    """The colour of passage ``number`` in every figure."""
    return _PASSAGE_COLORS((number - 1) % 10)


def passage_figure(runs: list[Run], number: int, path: Path) -> Path | None:
    """Fig. 7/8 for one passage: guide line before the cut, the planned (fitted) trajectory,
    the camera lines during the cut and the knife tip, in the x-y plane."""
    panels = [(run, next((p for p in run.passages if p.number == number), None)) for run in runs]
    if all(passage is None for _, passage in panels):
        return None
    fig, axes = _figure(1, len(runs), height=5.4, sharey=True)
    for ax, (run, passage) in zip(axes[0], panels):
        if passage is None:
            _absent(ax, run.label, f"no passage {number} in this run")
        else:
            _passage_axes(ax, run, passage)
    fig.suptitle(f"Passage {number}: knife path in the x-y plane (paper Figs. 7, 8)")
    return _save(fig, path)


def _passage_axes(ax: Axes, run: Run, passage: Passage) -> None:
    during = passage.lines_during
    if during:
        grid, low, high = _envelope(during)
        ax.fill_between(grid * MM, low * MM, high * MM, color=DURING, alpha=0.2, lw=0,
                        label=f"guide line during the cut: envelope of {len(during)} camera lines")
        shown = [during[round(i)] for i in np.linspace(0, len(during) - 1, min(LINES_SHOWN, len(during)))]
        for i, xy in enumerate(shown, 1):
            ax.plot(xy[:, 0] * MM, xy[:, 1] * MM, color=DURING, lw=0.9, alpha=0.25 + 0.75 * i / len(shown),
                    label=f"  {len(shown)} of them, evenly in time (darker = later)" if i == len(shown) else None)
    if passage.line_before is not None:
        ax.plot(passage.line_before[:, 0] * MM, passage.line_before[:, 1] * MM, color=BEFORE, ls="--", lw=1,
                marker=".", ms=3, label=f"guide line before the cut (camera, t = {passage.line_before_t:.2f} s)")
    planned = passage.planned_xy()
    ax.plot(planned[:, 0] * MM, planned[:, 1] * MM, color=PLANNED, lw=3.5, alpha=0.5,
            label="interpolated trajectory (quadratic fit, planned)")
    if passage.knife_xy.size:
        ax.plot(passage.knife_xy[:, 0] * MM, passage.knife_xy[:, 1] * MM, color=KNIFE, lw=1.2,
                label="knife tip (ground truth)")
    missing = [what for what, absent in (("camera lines", not run.has_guide_lines),
                                         ("knife positions", not passage.knife_xy.size)) if absent]
    if missing:
        ax.text(0.02, 0.02, f"not in the bag: {', '.join(missing)}", transform=ax.transAxes, fontsize="small",
                color="tab:red")
    ax.set(xlabel="x, along the cut (mm)", ylabel="y (mm)",
           title=f"{run.label}: z = {passage.depth:.2f} m, t = {passage.t_start:.2f}-{passage.t_end:.2f} s")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)


def _envelope(lines: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lowest and highest y of the lines over a common x grid (NaN where no line reaches)."""
    xs = np.concatenate([xy[:, 0] for xy in lines])
    grid = np.linspace(xs.min(), xs.max(), 300)
    ys = np.full((len(lines), grid.size), np.nan)
    for row, xy in zip(ys, lines):
        order = np.argsort(xy[:, 0])
        x, y = xy[order, 0], xy[order, 1]
        inside = (grid >= x[0]) & (grid <= x[-1])
        row[inside] = np.interp(grid[inside], x, y)
    reached = ~np.all(np.isnan(ys), axis=0)
    low, high = np.full(grid.size, np.nan), np.full(grid.size, np.nan)
    low[reached], high[reached] = np.nanmin(ys[:, reached], axis=0), np.nanmax(ys[:, reached], axis=0)
    return grid, low, high


def force_position_figure(runs: list[Run], path: Path) -> Path | None:
    """Fig. 9: pulling force along the pull and the pulling frame's y over time, passages shaded."""
    if not any(run.force_t.size or run.truth_t.size for run in runs):
        return None
    fig, axes = _figure(2, len(runs), height=6.0, sharex=True, sharey="row")
    for (top, bottom), run in zip(axes.T, runs):
        if run.force_t.size:
            top.plot(run.force_t, run.force, color="tab:purple", lw=0.6, label="measured pull (wrench along the pull)")
            top.axhline(run.params.pulling_controller.desired_force, color="gray", ls="--", lw=1,
                        label="desired force")
            top.legend(fontsize="x-small", loc="lower left")
        else:
            _absent(top, run.label, f"no {topics.WRENCH.name} in the bag")
        if run.truth_t.size:
            bottom.plot(run.truth_t, run.pulling_y, color="tab:green", lw=1.2, label="pulling frame y (ground truth)")
            bottom.legend(fontsize="x-small", loc="upper left")
        else:
            _absent(bottom, "", f"no {topics.GROUND_TRUTH.name} in the bag")
        for ax in (top, bottom):
            _mark_passages(ax, run, labelled=ax is bottom)
            ax.grid(alpha=0.3)
        top.set(title=run.label, ylabel="pulling force (N)")
        bottom.set(xlabel="sim time (s)", ylabel="pulling frame y (m)")
    fig.suptitle("Pulling force and pulling-frame y (paper Fig. 9); shaded: cutting phases")
    return _save(fig, path)


def links_cut_figure(runs: list[Run], path: Path) -> Path | None:
    """Links cut over time (ground truth), coloured by the passage that cut them."""
    if not any(run.truth_t.size for run in runs):
        return None
    fig, axes = _figure(1, len(runs), height=4.0, sharex=True, sharey=True)
    for ax, run in zip(axes[0], runs):
        if not run.truth_t.size:
            _absent(ax, run.label, f"no {topics.GROUND_TRUTH.name} in the bag")
            continue
        t, cut = run.truth_t, run.links_cut
        ax.plot(t, cut, color="0.6", lw=1, label="links cut (outside a cutting phase)")
        for passage in run.passages:
            during = (t >= passage.t_start) & (t <= passage.t_end)
            if not during.any():
                continue
            before = cut[max(int(np.searchsorted(t, passage.t_start)) - 1, 0)]
            ax.plot(t[during], cut[during], color=passage_color(passage.number), lw=2.2,
                    label=f"passage {passage.number} (z = {passage.depth:.2f} m): "
                          f"{cut[during][-1] - before:.0f} links")
        if run.links_broken.max() > 0:
            ax.plot(t, run.links_broken, color="black", ls=":", lw=1.2, label="links broken (torn, not cut)")
        ax.axhline(run.links_total, color="gray", ls="--", lw=1, label=f"all {run.links_total} links")
        ax.set(title=run.label, xlabel="sim time (s)", ylabel="links cut (count)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small", loc="upper left")
    fig.suptitle("Links cut by the knife over time, by passage")
    return _save(fig, path)


def camera_frame_figure(run: Run, path: Path) -> Path | None:
    """The eye-in-hand camera's frame at the middle of each passage's cut, with the guide line
    extracted from it drawn over it (:func:`arms_cell.report.camera_frames.camera_frames`); None
    when the bag has no frame with its line and camera pose."""
    frames = camera_frames(run)
    if not frames:
        return None
    columns = min(3, len(frames))
    rows = -(-len(frames) // columns)
    fig, axes = _figure(rows, columns, 2.9 * rows)
    for ax in axes.flat:
        ax.set_axis_off()
    for ax, (number, rgb, pixels, _) in zip(axes.flat, frames):
        ax.imshow(rgb)
        if pixels is not None:
            ax.plot(pixels[:, 0], pixels[:, 1], "-", color="cyan", linewidth=1.5, label="guide line extracted")
            ax.legend(loc="lower right", fontsize="small")
        ax.set_title(f"passage {number}" + ("" if pixels is not None else " (no line seen)"))
    return _save(fig, path)


def _mark_passages(ax: Axes, run: Run, labelled: bool) -> None:
    """Shade each passage's cutting phase; on ``labelled`` axes, name it at the bottom."""
    where = blended_transform_factory(ax.transData, ax.transAxes)
    for passage in run.passages:
        ax.axvspan(passage.t_start, passage.t_end, color=passage_color(passage.number), alpha=0.15, lw=0)
        if labelled:
            ax.text(0.5 * (passage.t_start + passage.t_end), 0.03, f"P{passage.number}", transform=where,
                    ha="center", va="bottom", fontsize="small", color=passage_color(passage.number))


def _absent(ax: Axes, title: str, why: str) -> None:
    ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", color="tab:red")
    ax.set_title(title)


def _figure(rows: int, columns: int, height: float, **share: object) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(COLUMN_WIDTH * columns, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, columns, squeeze=False, **share)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path

