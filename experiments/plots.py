"""Plots (matplotlib, Agg backend): induction runs, the analogues of the paper's Figs. 5 and 7,
and parse trees (``mpgrammar draw``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from grammar.errors import GrammarError  # noqa: E402
from grammar.tree import Tree, layout  # noqa: E402
from mpgrammar.files import atomic_write  # noqa: E402


def plot_posteriors(
    series: Mapping[str, Sequence[float]], path: str | Path, title: str = ""
) -> Path:
    """One panel per prior (normalised posterior over the accepted grammars) and one for the
    normalised likelihood; a dashed line marks the best grammar under grammar-poisson.

    The y axes carry plain tick labels (no offset); a constant series is drawn inside
    ``[0, 2 * value]`` so that it shows as a flat line at mid-height.

    Args:
        series: from :func:`grammar.reproduce.accepted_series`.
        path: the PNG to write.
        title: the figure's title.

    Returns:
        ``path``.
    """
    figure = posterior_figure(series, title)
    path = Path(path)
    try:
        with atomic_write(path, GrammarError, "plot", binary=True) as handle:
            figure.savefig(handle, dpi=100, format="png")
    finally:
        plt.close(figure)
    return path


def posterior_figure(series: Mapping[str, Sequence[float]], title: str = "") -> Figure:
    """The figure of :func:`plot_posteriors`, not yet saved (the caller closes it)."""
    names = [key for key in series if key.startswith("posterior:")] + ["likelihood"]
    index = list(series["index"])
    figure, axes = plt.subplots(len(names), 1, figsize=(7, 1.8 * len(names)), sharex=True)
    best = None
    if series.get("posterior:grammar-poisson"):
        values = list(series["posterior:grammar-poisson"])
        best = index[values.index(max(values))]
    for axis, name in zip(axes, names, strict=True):
        values = list(series[name])
        axis.plot(index, values, linewidth=1.0)
        axis.set_ylabel(name.replace("posterior:", ""), fontsize=8)
        # A nearly constant series (e.g. every accepted grammar has the same likelihood) would
        # otherwise get an offset label like "1e-14+1.587e-2" and a range of rounding noise.
        axis.ticklabel_format(axis="y", useOffset=False, style="plain")
        if values and max(values) - min(values) <= 1e-9 * max(abs(max(values)), 1e-300):
            axis.set_ylim(0.0, 2.0 * max(values) if max(values) > 0 else 1.0)
        if best is not None:
            axis.axvline(best, linestyle="--", color="gray", linewidth=0.8)
    axes[-1].set_xlabel("accepted grammar")
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    return figure


#: Inches per character of the longest label (the leaf spacing), per row, and the largest side
#: of a tree drawing (beyond it the drawing and its text are scaled down).
_TREE_INCH_PER_CHAR = 0.085
_TREE_INCH_PER_ROW = 0.65
_TREE_MAX_INCHES = 150.0
_TREE_FONT_SIZE = 9.0


def tree_figure(tree: Tree, title: str = "") -> Figure:
    """A parse tree drawn from :func:`grammar.tree.layout`: nonterminals boxed, terminals in
    italics on the bottom row in sentence order (the caller closes the figure).

    The leaf spacing fits the longest label, so labels of one row never overlap; a drawing
    larger than 150 inches on a side is scaled down, text included.
    """
    nodes = layout(tree)
    longest = max(len(node.label) for node in nodes)
    leaves = sum(node.is_terminal for node in nodes)
    rows = 1 + max(node.row for node in nodes)
    spacing = max(0.5, _TREE_INCH_PER_CHAR * longest + 0.25)
    width = spacing * leaves + 0.5
    height = _TREE_INCH_PER_ROW * rows + (0.9 if title else 0.5)
    scale = min(1.0, _TREE_MAX_INCHES / max(width, height))
    figure = plt.figure(figsize=(width * scale, height * scale))
    axis = figure.add_axes((0.0, 0.0, 1.0, 1.0 - (0.4 / height if title else 0.0)))
    axis.set_axis_off()
    axis.set_xlim(-0.5, leaves - 0.5)
    axis.set_ylim(rows - 0.5, -0.5)  # row 0 at the top
    font = max(1.0, _TREE_FONT_SIZE * scale)
    for node in nodes:
        if node.parent >= 0:
            parent = nodes[node.parent]
            axis.plot([parent.x, node.x], [parent.row, node.row], color="0.55", lw=0.8 * scale)
    for node in nodes:
        style: dict[str, Any] = {}
        if node.is_terminal:  # a white box hides the edge's end behind the name
            style = {"style": "italic", "color": "#1f3b73"}
            box: dict[str, Any] = {
                "boxstyle": "square,pad=0.1",
                "facecolor": "white",
                "edgecolor": "none",
            }
        else:
            box = {"boxstyle": "round,pad=0.3", "facecolor": "#eef2f7", "edgecolor": "0.4"}
            box["linewidth"] = 0.8 * scale
        axis.text(
            node.x, node.row, node.label, ha="center", va="center", fontsize=font, bbox=box, **style
        )
    if title:
        figure.suptitle(title, fontsize=font + 1, y=1.0 - 0.15 / height)
    return figure


def plot_tree(tree: Tree, path: str | Path, title: str = "") -> Path:
    """Draw ``tree`` to ``path``, atomically: a temporary file in the same folder, then a rename.

    Args:
        tree: the parse tree.
        path: the image; its suffix picks the format (``.png``, ``.svg``, ``.pdf``, ...).
        title: a line above the tree.

    Returns:
        ``path``.

    Raises:
        ValueError: matplotlib cannot write images of ``path``'s suffix.
        GrammarError: ``path`` cannot be written (naming it); no temporary file is left behind.
    """
    path = Path(path)
    figure = tree_figure(tree, title)
    try:
        kind = path.suffix.lstrip(".").lower()
        supported = figure.canvas.get_supported_filetypes()
        if kind not in supported:
            raise ValueError(
                f"{path}: cannot draw to a {path.suffix or 'suffix-less'} file "
                f"(supported: {', '.join('.' + k for k in sorted(supported))})"
            )
        with atomic_write(path, GrammarError, "image", binary=True) as stream:
            figure.savefig(stream, format=kind, dpi=100)
    finally:
        plt.close(figure)
    return path


def plot_learning_curve(
    rows: Sequence[Mapping[str, float]], path: str | Path, title: str = "", threshold: float = 0.9
) -> Path:
    """Success rate (with its 95% interval) against env steps, a dashed line at ``threshold``.

    Args:
        rows: learning-curve rows (``agents.training.CURVE_FIELDS``).
        path: the PNG to write.
        title: the figure's title.
        threshold: the success rate marked as the target.
    """
    steps = [float(row["env_steps"]) for row in rows]
    figure, axes = plt.subplots(figsize=(6, 3.5))
    axes.plot(steps, [float(row["success_rate"]) for row in rows], marker=".", label="success")
    axes.fill_between(
        steps,
        [float(row["success_low"]) for row in rows],
        [float(row["success_high"]) for row in rows],
        alpha=0.2,
        label="95% Wilson interval",
    )
    axes.axhline(threshold, linestyle="--", color="grey", linewidth=1)
    axes.set_xlabel("decisions (env steps)")
    axes.set_ylabel("success rate")
    axes.set_ylim(-0.02, 1.02)
    axes.set_title(title)
    axes.legend(loc="lower right")
    figure.tight_layout()
    with atomic_write(path, GrammarError, "plot", binary=True) as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
    return Path(path)


def plot_learning_curves(
    panels: Mapping[str, Mapping[str, Sequence[Mapping[str, float]]]],
    path: str | Path,
    threshold: float = 0.9,
    columns: int | None = None,
) -> Path:
    """One panel per title, one success-rate line per label (learning-curve rows), a dashed
    line at ``threshold``; the x axes in decisions (env steps). The panels fill rows of
    ``columns`` (default: all in one row)."""
    columns = columns or len(panels)
    n_rows = -(-len(panels) // columns)
    figure, axes = plt.subplots(
        n_rows, columns, figsize=(4.5 * columns, 3.5 * n_rows), squeeze=False
    )
    for panel in axes.flat[len(panels) :]:
        panel.set_visible(False)
    for panel, (title, series) in zip(axes.flat, panels.items(), strict=False):
        for label, rows in series.items():
            steps = [float(row["env_steps"]) for row in rows]
            panel.plot(steps, [float(row["success_rate"]) for row in rows], marker=".", label=label)
        panel.axhline(threshold, linestyle="--", color="grey", linewidth=1)
        panel.set_title(title)
        panel.set_xlabel("decisions (env steps)")
        panel.xaxis.set_major_formatter(FuncFormatter(_thousands))
        panel.set_ylim(-0.02, 1.02)
        panel.legend(loc="best", fontsize="x-small", framealpha=0.8)
    for row in axes:
        row[0].set_ylabel("success rate in the twin")
    figure.tight_layout()
    with atomic_write(path, GrammarError, "plot", binary=True) as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
    return Path(path)


def _thousands(value: float, _position: int) -> str:
    """An axis tick in thousands (``40k``), so that six-digit ticks do not run together."""
    return f"{value / 1000:g}k" if value else "0"
