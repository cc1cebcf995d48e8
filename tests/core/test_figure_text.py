"""What a figure says in words travels in its PNG (``framework.results.save_figure``, ``read_figure_text``):
titles, axis labels, legend entries and colourbar labels, unicode included; any other or broken picture
reads as None, so a report over a damaged folder still renders."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from framework.results import read_figure_text, save_figure  # noqa: E402


def test_a_saved_png_keeps_its_titles_labels_legend_and_colourbar(tmp_path):
    fig, ax = plt.subplots()
    image = ax.imshow([[1.0, 2.0], [3.0, 4.0]])
    fig.colorbar(image, ax=ax, label="cost-to-go (m)")
    ax.plot([0, 1], [0, 1], label="path ± 1 σ")
    ax.legend()
    ax.set(title="run 0", xlabel="x (m)", ylabel="y (m)")
    fig.suptitle("Fig. 2.9")
    path = save_figure(fig, tmp_path / "f.png")
    assert read_figure_text(path) == {
        "title": "Fig. 2.9",
        "legend": [],
        "axes": [
            {"title": "run 0", "xlabel": "x (m)", "ylabel": "y (m)", "legend": ["path ± 1 σ"], "colorbar": False},
            {"title": "", "xlabel": "", "ylabel": "cost-to-go (m)", "legend": [], "colorbar": True},
        ],
    }


def test_other_and_broken_pictures_read_as_none(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    svg = save_figure(fig, tmp_path / "f.svg")
    png = tmp_path / "plain.png"
    plt.figure().savefig(png)  # not through save_figure
    truncated = tmp_path / "truncated.png"
    fig, _ = plt.subplots()
    truncated.write_bytes(save_figure(fig, tmp_path / "whole.png").read_bytes()[:100])
    (tmp_path / "text.png").write_text("not a picture")
    for path in (svg, png, truncated, tmp_path / "text.png"):
        assert read_figure_text(path) is None, path
