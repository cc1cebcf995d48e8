"""Pictures of the infomax head: entropy over time per policy, the learning curves, and the belief map
animated beside the true room (a small GIF, matplotlib's PillowWriter)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from plugins.infomax.episode import Episode
from plugins.infomax.room import SocialRoom

COLOURS = {"random": "tab:gray", "greedy": "tab:orange", "dp": "tab:green", "learned": "tab:blue"}


def entropy_figure(panels: list[tuple[str, SocialRoom, dict[str, Episode]]]):
    """One panel per room: each policy's mean map entropy over time, with its standard error band."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.6), squeeze=False)
    for ax, (title, room, episodes) in zip(axes[0], panels):
        for name, episode in episodes.items():
            t = np.arange(len(episode.entropy)) * room.step_seconds
            mean = episode.entropy.mean(axis=1)
            sem = episode.entropy.std(axis=1) / np.sqrt(episode.entropy.shape[1])
            colour = COLOURS.get(name)
            ax.plot(t, mean, label=f"{name} ({episode.entropy[1:].mean():.3f})", color=colour, linewidth=1.2)
            ax.fill_between(t, mean - sem, mean + sem, color=colour, alpha=0.2, linewidth=0)
        ax.set_title(textwrap.fill(title, 60), fontsize=9)
        ax.set(xlabel="time (s)", ylabel="belief map entropy (bits)")
        ax.legend(fontsize=8)
    return fig


def learning_figure(curves: dict[str, tuple[float, ...]]):
    """The natural actor-critic's mean map entropy per iteration, per room it learned in."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    for label, curve in curves.items():
        ax.plot(np.arange(1, len(curve) + 1), curve, label=label)
    ax.set(title="natural actor-critic", xlabel="iteration", ylabel="mean entropy during the rollout (bits)")
    ax.legend(fontsize=8)
    return fig


def belief_gif(room: SocialRoom, episode: Episode, path: Path, frames: int, fps: int = 4) -> Path:
    """Room 0 of ``episode`` for its first ``frames`` steps: the true room (people coloured by expression,
    sounds marked) above the belief map (presence and expression probabilities), the view boxed in both.
    Written to a temporary file and renamed into place."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Rectangle

    L, S = room.locations, room.states
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(4.8, 3.2), gridspec_kw={"height_ratios": [1, S]})
    truth = top.imshow(np.zeros((1, L)), cmap="Set2", vmin=0, vmax=8, aspect="auto")
    top.set(yticks=[], xticks=range(L), title="room (colour: expression)")
    mic = [top.text(i, 0, "", ha="center", va="center", fontsize=9) for i in range(L)]
    beliefs = bottom.imshow(np.zeros((S, L)), cmap="Greys", vmin=0, vmax=1, aspect="auto", origin="lower")
    bottom.set(
        xticks=range(L), yticks=range(S), yticklabels=["nobody", *(f"expr {e}" for e in range(1, S))], xlabel="place"
    )
    views = [
        ax.add_patch(Rectangle((-0.5, -0.5), room.fov, height, fill=False, color="tab:red", linewidth=2))
        for ax, height in ((top, 1), (bottom, S))
    ]
    label = fig.suptitle("")
    fig.tight_layout()

    def draw(t: int):
        truth.set_data(np.where(episode.person[t, 0] > 0, episode.expression[t, 0], 0)[None].astype(float))
        for i, text in enumerate(mic):
            text.set_text("))" if episode.sound[t, 0, room.sector_of[i]] else "")
        beliefs.set_data(episode.belief[t, 0].T)
        for view in views:
            view.set_x(episode.head[t, 0] - 0.5)
        label.set_text(f"t = {t * room.step_seconds:.1f} s, entropy {episode.entropy[t, 0]:.2f} bits")
        return [truth, beliefs, *views, *mic, label]

    animation = FuncAnimation(fig, draw, frames=min(frames, len(episode.entropy)), blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    animation.save(tmp, writer=PillowWriter(fps=fps), dpi=50)
    plt.close(fig)
    tmp.replace(path)
    return path
