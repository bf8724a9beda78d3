"""The posterior plot of ``mpgrammar reproduce``, the parse-tree drawing of ``mpgrammar draw``,
the learning curves of ``train`` and ``twin-train``."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from experiments.plots import plot_posteriors, plot_tree, posterior_figure, tree_figure
from grammar.errors import GrammarError
from grammar.tree import Tree, layout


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


TREE = Tree("START", (Tree("MOVE", ("pick_near", Tree("TO", ("home",)))),))


def test_the_tree_figure_draws_every_node_where_the_layout_puts_it() -> None:
    figure = tree_figure(TREE, "a title")
    try:
        axis = figure.axes[0]
        texts = {t.get_text(): t.get_position() for t in axis.texts}
        expected = {node.label: (node.x, node.row) for node in layout(TREE)}
        assert texts == expected
        assert len(axis.lines) == len(expected) - 1  # one edge per node but the root
        assert figure.texts[0].get_text() == "a title"
        figure.canvas.draw()
        # The leaf spacing holds the longest label: the two leaves' boxes do not overlap.
        boxes = [t.get_window_extent() for t in axis.texts if t.get_text() in ("pick_near", "home")]
        assert not boxes[0].overlaps(boxes[1])
    finally:
        plt.close(figure)


def test_plot_tree_writes_atomically_and_cleans_up(tmp_path: Path, monkeypatch) -> None:
    path = plot_tree(TREE, tmp_path / "tree.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plt.imread(path).shape[2] in (3, 4)
    assert (tmp_path / "tree.svg").exists() is False
    assert plot_tree(TREE, tmp_path / "tree.svg").read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match=r"tree.xyz: cannot draw to a .xyz file \(supported:"):
        plot_tree(TREE, tmp_path / "tree.xyz")
    with pytest.raises(GrammarError, match=r"missing/tree.png: cannot write image \(No such"):
        plot_tree(TREE, tmp_path / "missing" / "tree.png")
    before = path.read_bytes()

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk full")

    monkeypatch.setattr("matplotlib.figure.Figure.savefig", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        plot_tree(TREE, path)
    assert path.read_bytes() == before  # the old image is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tree.png", "tree.svg"]  # no temp


def test_learning_curve_plots(tmp_path) -> None:
    from agents.training import CURVE_FIELDS
    from experiments.plots import plot_learning_curve, plot_learning_curves

    rows = [
        dict.fromkeys(CURVE_FIELDS, 0.0),
        {**dict.fromkeys(CURVE_FIELDS, 0.5), "env_steps": 4096.0},
    ]
    single = plot_learning_curve(rows, tmp_path / "one.png", "ppo")
    panels = {"tic-tac-toe": {"ppo": rows, "maskable-ppo": rows}, "toolbox": {"ppo": rows}}
    both = plot_learning_curves(panels, tmp_path / "all.png")
    assert single.read_bytes()[:4] == both.read_bytes()[:4] == b"\x89PNG"
