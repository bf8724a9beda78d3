"""The posterior plot of ``mpgrammar reproduce``."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from experiments.plots import plot_posteriors, posterior_figure


def _series(likelihood: list[float]) -> dict[str, list[float]]:
    n = len(likelihood)
    return {
        "index": [float(i) for i in range(n)],
        "posterior:grammar-poisson": [float(i + 1) / (n * (n + 1) / 2) for i in range(n)],
        "likelihood": likelihood,
    }


def test_a_constant_likelihood_has_no_offset_label_and_a_sensible_range() -> None:
    # Normalised over 63 grammars of equal likelihood, with rounding noise of 1e-16.
    value = 1.0 / 63.0
    figure = posterior_figure(_series([value, value + 1e-16, value, value - 1e-16] * 3))
    try:
        figure.canvas.draw()
        axis = figure.axes[-1]
        assert axis.yaxis.get_offset_text().get_text() == ""
        low, high = axis.get_ylim()
        assert low <= value <= high
        assert high - low == pytest.approx(2 * value)
        labels = [t.get_text() for t in axis.get_yticklabels()]
        assert not any("e-" in label for label in labels), labels
    finally:
        plt.close(figure)


def test_a_varying_series_keeps_its_own_range(tmp_path: Path) -> None:
    figure = posterior_figure(_series([0.1, 0.2, 0.3, 0.4]))
    try:
        low, high = figure.axes[-1].get_ylim()
        assert 0.05 < low < 0.1 and 0.4 < high < 0.45
    finally:
        plt.close(figure)
    path = plot_posteriors(_series([0.1, 0.2, 0.3, 0.4]), tmp_path / "p.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
