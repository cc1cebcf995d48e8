"""Exact dynamic programming for the head's POMDP, and where it stops being feasible (thesis 1.6).

The thesis first solved the information-seeking POMDP exactly and found it "worked well as long as the
number of locations and sensory observations was small" and was "utterly impractical" at realistic
sizes. Here the DP is the exact Bellman recursion on the belief MDP over a finite horizon ``H``:

    Q_h(b, a) = sum_o P(o | b, a) [H(b) - H(b'_{a,o}) + discount * max_a' Q_{h-1}(b'_{a,o}, a')],  Q_0 = 0,

with ``b'_{a,o}`` the filter's posterior after turning by ``a`` and seeing ``o`` (every camera report of
the places in view times every microphone pattern) and the reward the entropy reduction. The head acts
on ``argmax_a Q_H`` at every step (receding horizon). One decision expands
``sum_{h=1..H} (|A| |O|)^h`` belief states: ``|O| = S^fov * 2^sectors`` grows exponentially with the
field of view, the expressions and the room's width, so the policy refuses a room whose count exceeds
``max_beliefs`` (``DPInfeasible``) instead of running out of memory.
"""

from __future__ import annotations

import itertools
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np

from framework.errors import UserError
from framework.schema import bounded
from plugins.infomax import belief as bm
from plugins.infomax.policies import Actor, HeadPolicy, prefer_small_turns
from plugins.infomax.room import SocialRoom


class DPInfeasible(UserError):
    """The room is too large for exact dynamic programming within ``max_beliefs``; ``belief_states`` says
    how many one decision would expand."""

    def __init__(self, message: str, belief_states: int):
        super().__init__(message)
        self.belief_states = belief_states


@dataclass
class DPConfig:
    horizon: int = bounded(3, ge=1)  # steps looked ahead by the exact Bellman recursion
    discount: float = bounded(0.9, ge=0, le=1)  # weight of the entropy reduction one step later
    max_beliefs: float = bounded(2.0e6, ge=1)  # refuse a room whose one decision expands more belief states


def observations(room: SocialRoom) -> int:
    """Distinct sensor reports per step: every camera report of the places in view or a blurred frame,
    times every sound pattern."""
    return (room.states**room.fov + 1) * 2**room.sectors


def belief_states(room: SocialRoom, horizon: int) -> int:
    """Belief states one decision of horizon ``horizon`` expands (per room)."""
    branching = room.n_actions * observations(room)
    return sum(branching**h for h in range(1, horizon + 1))


def deepest_bytes(room: SocialRoom, horizon: int) -> int:
    """Memory of the deepest level's beliefs (float64), which dominates a decision's peak."""
    return (room.n_actions * observations(room)) ** horizon * room.locations * room.states * 8


def q_values(room: SocialRoom, belief: np.ndarray, head: np.ndarray, horizon: int, discount: float) -> np.ndarray:
    """``Q_horizon(b, a)`` for each of the N beliefs and each action: ``[N, n_actions]``. Turns that the
    panorama's end clips onto the same orientation share one subtree."""
    N, A = len(head), room.n_actions
    target = room.turn(head[:, None], np.arange(A))  # [N, A]
    same = np.argmax(target[:, :, None] == target[:, None, :], axis=2)  # first such action
    node, action = np.nonzero(same == np.arange(A))
    q = np.zeros((N, A))
    q[node, action] = _turn_values(room, belief[node], head[node], target[node, action], horizon, discount)
    return q[np.arange(N)[:, None], same]


def _turn_values(
    room: SocialRoom, belief: np.ndarray, head: np.ndarray, target: np.ndarray, horizon: int, discount: float
) -> np.ndarray:
    """``Q_horizon`` of turning each of the P beliefs' heads to ``target[P]``: the expectation over every
    camera report (or a blurred frame) and every sound pattern, recursing into the reports that can happen."""
    P, L, S = len(head), room.locations, room.states
    reports = np.array(list(itertools.product(range(S), repeat=room.fov)))  # [R, fov]
    sounds = np.array(list(itertools.product((False, True), repeat=room.sectors)))  # [M, K]
    R, M = len(reports), len(sounds)
    predicted = bm.predict(room, belief)
    places = target[:, None] + np.arange(room.fov)
    report = (predicted @ room.camera_likelihood)[np.arange(P)[:, None], places]  # [P, fov, O]
    blur = np.where(target != head, room.turn_blur, 0.0)[:, None]  # [P, 1]
    camera_p = np.concatenate([report[:, np.arange(room.fov), reports].prod(axis=-1) * (1 - blur), blur], axis=1)
    seen = bm.update_camera(
        room, np.repeat(predicted, R, axis=0), np.repeat(target, R), np.tile(reports, (P, 1))
    ).reshape(P, R, L, S)
    seen = np.concatenate([seen, predicted[:, None]], axis=1).reshape(P * (R + 1), L, S)  # the last: blurred
    heard = bm.sound_probability(room, seen)  # [P(R+1), K]
    sound_p = np.prod(np.where(sounds[None], heard[:, None], 1 - heard[:, None]), axis=-1)  # [P(R+1), M]
    posterior = np.stack(
        [bm.update_sound(room, seen, np.broadcast_to(pattern, (len(seen), room.sectors))) for pattern in sounds], axis=1
    ).reshape(-1, L, S)  # [P(R+1)M, L, S]
    probability = (camera_p.reshape(-1, 1) * sound_p).reshape(-1)
    value = np.repeat(bm.entropy(belief), (R + 1) * M) - bm.entropy(posterior)
    if horizon > 1:
        live = probability > 0
        later = q_values(room, posterior[live], np.repeat(target, (R + 1) * M)[live], horizon - 1, discount)
        value[live] += discount * later.max(axis=1)
    return (probability * value).reshape(P, -1).sum(axis=1)


class DPActor(Actor):
    def __init__(self, room: SocialRoom, horizon: int, discount: float):
        self.room, self.horizon, self.discount = room, horizon, discount

    def act(self, belief, head):
        return prefer_small_turns(q_values(self.room, belief, head, self.horizon, self.discount), self.room)


class DynamicProgramming(HeadPolicy):
    """Exact finite-horizon DP on the belief MDP (receding horizon); refuses rooms beyond ``max_beliefs``."""

    def __init__(self, config: DPConfig):
        self.config = config
        self.horizon, self.discount, self.max_beliefs = config.horizon, config.discount, config.max_beliefs

    def check(self, room: SocialRoom) -> None:
        """``DPInfeasible`` naming the count when one decision would expand more than ``max_beliefs`` states."""
        count = belief_states(room, self.horizon)
        if count > self.max_beliefs:
            raise DPInfeasible(
                f"dp: a room of {room.describe()} has {observations(room)} reports per step, so one decision of "
                f"horizon {self.horizon} expands {count:.3g} belief states ({deepest_bytes(room, self.horizon) / 2**30:.3g} "
                f"GiB), over max_beliefs={self.max_beliefs:.3g}: exact DP only works for tiny rooms; use the learned policy",
                count,
            )

    def fit(self, room):
        self.check(room)
        return DPActor(room, self.horizon, self.discount)


def scaling_table(policy: DynamicProgramming, rooms: list[SocialRoom]) -> list[dict]:
    """Per room: reports per step, belief states and memory of one decision, and, where the policy does
    not refuse it, the measured seconds and peak traced memory of one decision from the stationary belief."""
    rows = []
    for room in rooms:
        row = {
            "locations": room.locations,
            "fov": room.fov,
            "expressions": room.expressions,
            "sectors": room.sectors,
            "observations": observations(room),
            "belief_states": belief_states(room, policy.horizon),
            "deepest_mib": deepest_bytes(room, policy.horizon) / 2**20,
            "feasible": True,
        }
        try:
            actor = policy.fit(room)
        except DPInfeasible:
            rows.append({**row, "feasible": False})
            continue
        tracemalloc.start()
        started = time.perf_counter()
        actor.act(bm.prior(room, 1), np.zeros(1, dtype=np.int64))
        row["seconds"] = time.perf_counter() - started
        row["peak_mib"] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        rows.append(row)
    return rows
