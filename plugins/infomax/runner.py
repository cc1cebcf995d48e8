"""Runner ``infomax``: the social-SLAM head of thesis 1.6, every policy in the same rooms.

Each configured policy is fitted to the room model (``room``) and run for ``steps`` steps in ``rooms``
rooms from the same seed; the exact DP refuses a room that is too large (``DPInfeasible``: its message
is logged and ``dp_refused_belief_states`` records the count, the others go on). All policies are also
fitted to and run in ``tiny_room``, small enough for the DP, where ``tiny.agreement.<policy>`` is the share of the DP's visited belief states in
which the policy turns the head to the same orientation as the DP.

Writes ``metrics.json`` (``entropy_mean.<policy>``: the mean belief-map entropy in bits over the
episode; ``behaviour.<policy>``: dwell time on a face, attention switches per minute, latency to a
sound; the ``tiny`` comparison; ``dp_scaling``: belief states and memory of one DP decision per room
size), ``dp_scaling.md`` (the same with measured seconds, which with every other wall-clock number go to
``timings.json``), ``figures/entropy.png``, ``figures/learning.png`` and ``figures/belief.gif`` (the
learned policy's first room). A sweep adds ``behaviours.md``: the behaviour numbers per job.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.build import component_field
from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.schema import bounded
from plugins.infomax.dp import DPConfig, DPInfeasible, DynamicProgramming, scaling_table
from plugins.infomax.episode import Episode, behaviours, rollout
from plugins.infomax.nac import NACConfig
from plugins.infomax.policies import HeadPolicy
from plugins.infomax.room import SocialRoom, SocialRoomConfig


def _node(plugin: str, schema: type | None = None, **changes: Any) -> dict[str, Any]:
    """A component node with every field of its schema spelled out, so each is overridable by its plain key
    (``runner.policies.learned.iterations=40``)."""
    return {"plugin": plugin, **(dataclasses.asdict(schema()) if schema else {}), **changes}


@dataclass
class InfomaxConfig:
    room: Any = component_field("room", default_factory=lambda: _node("social_room", SocialRoomConfig))
    # Small enough for exact DP: 3 places, one seen at a time, faces without expressions, one sector.
    tiny_room: Any = component_field(
        "room",
        default_factory=lambda: _node("social_room", SocialRoomConfig, locations=3, fov=1, expressions=1, mic_sector=3),
    )
    policies: dict[str, Any] = component_field(
        "head_policy",
        default_factory=lambda: {
            "random": _node("random"),
            "greedy": _node("greedy"),
            "dp": _node("dp", DPConfig),
            "learned": _node("nac", NACConfig),
        },
    )
    rooms: int = bounded(64, ge=1)  # evaluation rooms per policy
    steps: int = bounded(240, ge=1)  # evaluation steps (2 minutes at 0.5 s a step)
    tiny_rooms: int = bounded(32, ge=1)
    tiny_steps: int = bounded(100, ge=1)
    # Room sizes of the DP table, [locations, fov, expressions] (the tiny room's other settings).
    dp_sizes: list[list[int]] = field(
        default_factory=lambda: [[3, 1, 1], [4, 1, 1], [4, 2, 1], [5, 2, 2], [6, 3, 2], [8, 3, 2]]
    )
    gif_frames: int = bounded(40, ge=0)  # 0: no GIF

    def __post_init__(self):
        if all(node is None for node in self.policies.values()):
            raise ConfigError("policies: empty; name at least one, e.g. {learned: {plugin: nac}}")
        for i, size in enumerate(self.dp_sizes):  # refused now, not after the whole comparison ran
            if len(size) != 3:
                raise ConfigError(f"dp_sizes[{i}]: each entry is [locations, fov, expressions], got {size}")
            if isinstance(self.tiny_room, dict) and self.tiny_room.get("plugin") == "social_room":
                names = {f.name for f in dataclasses.fields(SocialRoomConfig)}  # others: the room's own check
                settings = {k: v for k, v in self.tiny_room.items() if k in names}
                try:
                    SocialRoomConfig(**{**settings, **dict(zip(("locations", "fov", "expressions"), size))})
                except ConfigError as error:
                    raise ConfigError(f"dp_sizes[{i}]={list(size)}: {error}") from None


class InfomaxRunner(Runner):
    """Fit random, greedy, DP and natural actor-critic head policies; compare their belief entropy and behaviours."""

    metric_names = ("entropy_mean", "entropy_sem", "behaviour", "tiny", "*_refused_belief_states", "dp_scaling")

    def __init__(
        self, config: InfomaxConfig, *, room: SocialRoom, tiny_room: SocialRoom, policies: dict[str, HeadPolicy]
    ):
        c = self.config = config
        self.room, self.tiny_room, self.policies = room, tiny_room, policies
        self.rooms, self.steps, self.tiny_rooms, self.tiny_steps = c.rooms, c.steps, c.tiny_rooms, c.tiny_steps
        self.dp_sizes, self.gif_frames = [list(size) for size in c.dp_sizes], c.gif_frames

    def compare(self, ctx, room: SocialRoom, n_rooms: int, steps: int, label: str):
        """Fit and run every policy in ``room`` (the same seeded rooms for each); ``(episodes, actors,
        refusals, seconds)``."""
        episodes, actors, refused, seconds = {}, {}, {}, {}
        for name, policy in self.policies.items():
            started = time.perf_counter()
            try:
                actors[name] = policy.fit(room)
            except DPInfeasible as error:
                refused[name] = error.belief_states
                ctx.log(f"{label}: {error}")
                continue
            fitted = time.perf_counter()
            episodes[name] = rollout(room, actors[name], n_rooms, steps, ctx.rng(f"runner.{label}.evaluation"))
            seconds[name] = {"fit": fitted - started, "run": time.perf_counter() - fitted}
            ctx.log(f"{label}: {name} mean entropy {episodes[name].entropy[1:].mean():.3f} bits")
        return episodes, actors, refused, seconds

    def run(self, ctx) -> dict[str, Any]:
        import torch

        torch.set_num_threads(1)  # the policies' tensors are small; threads only contend on a shared machine
        episodes, actors, refused, seconds = self.compare(ctx, self.room, self.rooms, self.steps, "main")
        tiny, tiny_actors, _, tiny_seconds = self.compare(ctx, self.tiny_room, self.tiny_rooms, self.tiny_steps, "tiny")
        metrics: dict[str, Any] = {
            "entropy_mean": {name: float(e.entropy[1:].mean()) for name, e in episodes.items()},
            "entropy_sem": {name: _sem(e) for name, e in episodes.items()},
            "behaviour": {name: behaviours(self.room, e) for name, e in episodes.items()},
            "tiny": {
                "entropy_mean": {name: float(e.entropy[1:].mean()) for name, e in tiny.items()},
                "entropy_sem": {name: _sem(e) for name, e in tiny.items()},
            },
        }
        if "dp" in tiny:
            metrics["tiny"]["agreement"] = {
                name: _agreement(self.tiny_room, tiny["dp"], actor)
                for name, actor in tiny_actors.items()
                if name != "dp"
            }
        metrics.update({f"{name}_refused_belief_states": count for name, count in refused.items()})
        timings: dict[str, Any] = {"main": seconds, "tiny": tiny_seconds}
        dp = next((p for p in self.policies.values() if isinstance(p, DynamicProgramming)), None)
        if dp is not None:
            table = scaling_table(dp, [self._sized(*size) for size in self.dp_sizes])
            metrics["dp_scaling"] = [
                {k: v for k, v in row.items() if k not in ("seconds", "peak_mib")} for row in table
            ]
            timings["dp_scaling"] = table
            ctx.write_text("dp_scaling.md", _scaling_markdown(dp, table))
        ctx.write_json("timings.json", timings)
        self._pictures(ctx, episodes, tiny, {**actors, **{f"tiny {n}": a for n, a in tiny_actors.items()}})
        return metrics

    def _sized(self, locations: int, fov: int, expressions: int) -> SocialRoom:
        settings = {f.name: getattr(self.tiny_room, f.name) for f in dataclasses.fields(SocialRoomConfig)}
        return SocialRoom(
            SocialRoomConfig(**{**settings, "locations": locations, "fov": fov, "expressions": expressions})
        )

    def _pictures(self, ctx, episodes: dict[str, Episode], tiny: dict[str, Episode], actors: dict) -> None:
        from plugins.infomax import render

        ctx.save_figure(
            render.entropy_figure(
                [
                    (f"room:\n{self.room.describe()}", self.room, episodes),
                    (f"tiny room:\n{self.tiny_room.describe()}", self.tiny_room, tiny),
                ]
            ),
            "figures/entropy.png",
        )
        curves = {name: actor.history for name, actor in actors.items() if actor.history}
        if curves:
            ctx.save_figure(render.learning_figure(curves), "figures/learning.png")
        shown = "learned" if "learned" in episodes else next(iter(episodes), None)
        if self.gif_frames and shown is not None:
            render.belief_gif(self.room, episodes[shown], ctx.path("figures/belief.gif"), self.gif_frames)

    @classmethod
    def report_sweep(cls, sweep) -> None:
        """``behaviours.md``: per job, what it varied, each policy's mean entropy and the learned behaviours."""
        done = [r for r in sweep.rows if r["status"] == "COMPLETED"]
        if not done:
            return
        varied = sorted({k for r in done for k in r["overrides"]} - {"experiment"})
        policies = sorted({k.split(".")[1] for r in done for k in r["metrics"] if k.startswith("entropy_mean.")})
        numbers = ["dwell_s", "switches_per_min", "sound_latency_s"]
        header = [*varied, *(f"H {p}" for p in policies), *(f"learned {n}" for n in numbers)]
        lines = [
            "# Infomax head: entropy and behaviours per job",
            "",
            (
                "Mean belief-map entropy (bits, lower is better) of each policy, and the learned policy's "
                "behaviour numbers: dwell time on a face (tracking), attention switches per minute, latency "
                "to turn to a sound (thesis 1.6)."
            ),
            "",
            "| " + " | ".join(header) + " |",
            "|" + "---|" * len(header),
        ]
        wins = 0
        for row in done:
            m = row["metrics"]
            cells = [row["overrides"].get(k, "") for k in varied]
            cells += [_cell(m.get(f"entropy_mean.{p}")) for p in policies]
            cells += [_cell(m.get(f"behaviour.learned.{n}")) for n in numbers]
            lines.append("| " + " | ".join(map(str, cells)) + " |")
            rivals = [m[f"entropy_mean.{p}"] for p in ("random", "greedy") if f"entropy_mean.{p}" in m]
            wins += bool(rivals) and m.get("entropy_mean.learned", np.inf) < min(rivals)
        lines += [
            "",
            (f"The learned policy has the lowest entropy of learned, greedy and random in {wins} of {len(done)} jobs."),
            "",
        ]
        sweep.write_text("behaviours.md", "\n".join(lines))


def _sem(episode: Episode) -> float:
    """Standard error of the mean entropy across the (independent) rooms."""
    per_room = episode.entropy[1:].mean(axis=0)
    return float(per_room.std(ddof=1) / np.sqrt(len(per_room))) if len(per_room) > 1 else 0.0


def _agreement(room: SocialRoom, dp_episode: Episode, actor) -> float:
    """Share of the DP's visited belief states where ``actor`` turns to the same orientation as the DP did."""
    belief = dp_episode.belief[:-1].reshape(-1, room.locations, room.states)
    head = dp_episode.head[:-1].reshape(-1)
    return float(np.mean(room.turn(head, actor.act(belief, head)) == room.turn(head, dp_episode.action.reshape(-1))))


def _cell(value) -> str:
    return f"{value:.3f}" if isinstance(value, float) else ("" if value is None else str(value))


def _scaling_markdown(dp: DynamicProgramming, table: list[dict]) -> str:
    lines = [
        f"# Exact DP: cost of one decision (horizon {dp.horizon}, limit {dp.max_beliefs:.3g} belief states)",
        "",
        (
            "Belief states are the tree's size before pruning impossible reports; memory is that of its deepest "
            "level; seconds and peak traced memory are measured from the stationary belief where the DP runs."
        ),
        "",
        "| places | fov | expressions | sectors | reports/step | belief states | deepest level MiB | seconds | peak MiB |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in table:
        measured = f"{row['seconds']:.3g} | {row['peak_mib']:.3g}" if row["feasible"] else "refused | refused"
        lines.append(
            f"| {row['locations']} | {row['fov']} | {row['expressions']} | {row['sectors']} | "
            f"{row['observations']} | {row['belief_states']:.3g} | {row['deepest_mib']:.3g} | {measured} |"
        )
    return "\n".join(lines) + "\n"


@hookimpl
def register_components(register):
    register(
        "runner",
        "infomax",
        InfomaxRunner,
        InfomaxConfig,
        "fit and compare head policies in the social room: entropy, behaviours, DP scaling, figures and a GIF",
    )
