"""Plots of induction runs (matplotlib, Agg backend): the analogues of the paper's Figs. 5 and 7."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from grammar.errors import GrammarError  # noqa: E402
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
