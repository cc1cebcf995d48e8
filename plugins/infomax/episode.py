"""Episodes of the head in B rooms, and the behaviour numbers measured on them.

One step is: the actor picks a turn from the belief map, the room moves its people and reports what
the camera and microphones sense, the filter updates the map. ``rollout`` records everything a figure
or a behaviour number needs; ``behaviours`` turns a record into the three numbers of the thesis'
emergent behaviours (section 1.6: "tracking individual faces, [switching] its attention between people,
and turning to look towards sudden outbursts of sound"):

- ``dwell_s``: mean length of an unbroken stretch during which one person stays in view (tracking);
- ``switches_per_min``: how often the attended person (the one in view nearest the view's centre)
  changes to another person;
- ``sound_latency_s``: after a sound from a sector out of view, the time until the view reaches it
  (over the sounds it reaches within the episode; ``sounds_reached`` is their share).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plugins.infomax import belief as bm
from plugins.infomax.policies import Actor
from plugins.infomax.room import Observation, RoomState, SocialRoom


def advance(
    room: SocialRoom, state: RoomState, belief: np.ndarray, action: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, Observation]:
    """One step of B rooms: turn, people, sensors, filter; the new belief and what was sensed."""
    observation = room.step(state, action, rng)
    return bm.filter_step(room, belief, state.head, observation), observation


@dataclass
class Episode:
    """``T`` steps in ``B`` rooms: ``entropy[T+1, B]`` (bits), ``head[T+1, B]``, ``person[T+1, B, L]``,
    ``expression[T+1, B, L]``, ``sound[T+1, B, K]`` (row 0: none heard yet), ``belief[T+1, B, L, S]``,
    ``action[T, B]``."""

    entropy: np.ndarray
    head: np.ndarray
    person: np.ndarray
    expression: np.ndarray
    sound: np.ndarray
    belief: np.ndarray
    action: np.ndarray


def rollout(room: SocialRoom, actor: Actor, n_rooms: int, steps: int, rng: np.random.Generator) -> Episode:
    """``steps`` steps of ``actor`` in ``n_rooms`` rooms from the stationary room and belief."""
    state = room.reset(n_rooms, rng)
    belief = bm.prior(room, n_rooms)
    record = {name: [] for name in ("entropy", "head", "person", "expression", "sound", "belief", "action")}

    def keep(sound: np.ndarray) -> None:
        record["entropy"].append(bm.entropy(belief))
        record["head"].append(state.head.copy())
        record["person"].append(state.person.copy())
        record["expression"].append(state.expression.copy())
        record["sound"].append(sound)
        record["belief"].append(belief)

    keep(np.zeros((n_rooms, room.sectors), dtype=bool))
    for _ in range(steps):
        action = actor.act(belief, state.head)
        belief, observation = advance(room, state, belief, action, rng)
        record["action"].append(action)
        keep(observation.sound)
    return Episode(**{name: np.array(values) for name, values in record.items()})


def behaviours(room: SocialRoom, episode: Episode) -> dict[str, float | None]:
    """The behaviour numbers of an episode, averaged over its rooms (see the module docstring)."""
    T, B = episode.action.shape
    visible = np.stack([room.visible(h) for h in episode.head])  # [T+1, B, L]
    in_view = np.where(visible, episode.person, 0)
    centre = episode.head[..., None] + (room.fov - 1) / 2
    distance = np.where(in_view > 0, np.abs(np.arange(room.locations) - centre), np.inf)
    nearest = np.take_along_axis(in_view, distance.argmin(axis=-1)[..., None], axis=-1)[..., 0]  # 0: nobody
    dwell, switches, latency, sounds, reached = [], 0, [], 0, 0
    sector_seen = (visible.astype(np.int64) @ room.in_sector) > 0  # [T+1, B, K]
    for b in range(B):
        since: dict[int, int] = {}
        for t in range(T + 1):
            now = set(in_view[t, b][in_view[t, b] > 0].tolist())
            for person in [p for p in since if p not in now]:
                dwell.append(t - since.pop(person))
            for person in now - since.keys():
                since[person] = t
        dwell.extend(T + 1 - t0 for t0 in since.values())
        attended = nearest[:, b][nearest[:, b] > 0]
        switches += int((attended[1:] != attended[:-1]).sum())
        for t, k in zip(*np.nonzero(episode.sound[:, b] & ~sector_seen[:, b])):
            sounds += 1
            later = np.nonzero(sector_seen[t + 1 :, b, k])[0]
            if len(later):
                reached += 1
                latency.append(later[0] + 1)
    seconds, minutes = room.step_seconds, T * B * room.step_seconds / 60
    return {
        "dwell_s": float(np.mean(dwell)) * seconds if dwell else 0.0,
        "switches_per_min": switches / minutes,
        "sound_latency_s": float(np.mean(latency)) * seconds if latency else None,
        "sounds_reached": reached / sounds if sounds else None,
    }
