"""Plots of induction runs (matplotlib, Agg backend): the analogues of the paper's Figs. 5 and 7."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_posteriors(
    series: Mapping[str, Sequence[float]], path: str | Path, title: str = ""
) -> Path:
    """One panel per prior (normalised posterior over the accepted grammars) and one for the
    normalised likelihood; a dashed line marks the best grammar under grammar-poisson.

    Args:
        series: from :func:`grammar.reproduce.accepted_series`.
        path: the PNG to write.
        title: the figure's title.
    """
    names = [key for key in series if key.startswith("posterior:")] + ["likelihood"]
    index = list(series["index"])
    figure, axes = plt.subplots(len(names), 1, figsize=(7, 1.8 * len(names)), sharex=True)
    best = None
    if series.get("posterior:grammar-poisson"):
        values = list(series["posterior:grammar-poisson"])
        best = index[values.index(max(values))]
    for axis, name in zip(axes, names, strict=True):
        axis.plot(index, series[name], linewidth=1.0)
        axis.set_ylabel(name.replace("posterior:", ""), fontsize=8)
        if best is not None:
            axis.axvline(best, linestyle="--", color="gray", linewidth=0.8)
    axes[-1].set_xlabel("accepted grammar")
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    path = Path(path)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
