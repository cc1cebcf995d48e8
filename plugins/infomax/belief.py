"""The belief map of the infomax head (thesis Fig. 1.16, right) and its Bayes filter.

Per place, a distribution over "nobody" and "a person with expression e": ``belief[B, L, S]``. The
prediction step pushes it through the people dynamics of ``SocialRoom`` (leave, move, enter, change
expression); the update multiplies in the face detector's likelihood for the places in view and the
microphone array's for every sector. The map is factored per place (the figure's map is one number per
place), so where the room couples places (a person moving into a free neighbour; one sound from a
sector of several places) each place's posterior marginal is computed exactly from the factored prior
and the product is kept: the assumed-density filter of Boyen & Koller (1998).

Its Shannon entropy (bits, summed over places) is what the head reduces: the reward of a step is the
entropy before it minus the entropy after it.
"""

from __future__ import annotations

import numpy as np

from plugins.infomax.room import Observation, SocialRoom


def prior(room: SocialRoom, n_rooms: int) -> np.ndarray:
    """The stationary belief: occupied with the enter/leave balance, any expression equally likely."""
    belief = np.empty((n_rooms, room.locations, room.states))
    belief[..., 0] = 1 - room.occupancy()
    belief[..., 1:] = room.occupancy() / room.expressions
    return belief


def entropy(belief: np.ndarray) -> np.ndarray:
    """Shannon entropy in bits of each room's map (summed over the places): ``[...]`` for ``[..., L, S]``."""
    return place_entropy(belief).sum(axis=-1)


def place_entropy(belief: np.ndarray) -> np.ndarray:
    """Bits per place, ``[..., L]``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(belief > 0, belief * np.log2(belief), 0.0)
    return -terms.sum(axis=-1)


def predict(room: SocialRoom, belief: np.ndarray) -> np.ndarray:
    """The belief one step of people dynamics later, in the order ``SocialRoom`` simulates them."""
    p = belief.copy()
    leave = room.leave_rate * p[..., 1:].sum(axis=-1)
    p[..., 1:] *= 1 - room.leave_rate
    p[..., 0] += leave
    half = room.move_rate / 2
    for step in (-1, 1):  # left pass, then right pass
        empty = p[..., 0]
        out = np.zeros(p.shape[:-1])  # P(the person here moves out | someone here)
        incoming = np.zeros_like(p[..., 1:])  # P(a person with expression e arrives from the neighbour)
        if step < 0:
            out[..., 1:] = half * empty[..., :-1]
            incoming[..., :-1, :] = half * p[..., 1:, 1:]
        else:
            out[..., :-1] = half * empty[..., 1:]
            incoming[..., 1:, :] = half * p[..., :-1, 1:]
        occupied = 1 - empty
        moved = p.copy()
        moved[..., 1:] = p[..., 1:] * (1 - out)[..., None] + empty[..., None] * incoming
        moved[..., 0] = empty * (1 - incoming.sum(axis=-1)) + occupied * out
        p = moved
    enter = room.arrival_rate * p[..., 0]
    p[..., 0] -= enter
    p[..., 1:] += enter[..., None] / room.expressions
    if room.expressions > 1:
        change = room.expression_rate
        occupied = p[..., 1:].sum(axis=-1, keepdims=True)
        p[..., 1:] = p[..., 1:] * (1 - change) + (occupied - p[..., 1:]) * change / (room.expressions - 1)
    return p


def _normalise(p: np.ndarray) -> np.ndarray:
    """Each distribution scaled to sum 1; an all-zero one (a report of probability 0, which only the DP
    enumerates) stays zero."""
    total = p.sum(axis=-1, keepdims=True)
    return np.divide(p, total, out=np.zeros_like(p), where=total > 0)


def update_camera(room: SocialRoom, belief: np.ndarray, head: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Bayes' rule with the face detector's reports ``camera[B, fov]`` for the places in view."""
    p = belief.copy()
    rows = np.arange(len(head))[:, None]
    places = head[:, None] + np.arange(room.fov)
    likelihood = room.camera_likelihood[:, camera].transpose(1, 2, 0)  # [B, fov, S]
    p[rows, places] = _normalise(p[rows, places] * likelihood)
    return p


def _silent_places(room: SocialRoom, belief: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P(silent | state s)`` ``[S]`` and ``P(place silent)`` ``[..., L]`` under the belief (> 0: the
    room keeps speech_rate below 1)."""
    silent_given = np.where(np.arange(room.states) > 0, 1 - room.speech_rate, 1.0)
    return silent_given, (belief * silent_given).sum(axis=-1)


def sound_probability(room: SocialRoom, belief: np.ndarray) -> np.ndarray:
    """``P(a sound is heard from sector k)``, ``[..., K]``."""
    _, silent_place = _silent_places(room, belief)
    return 1 - (1 - room.mic_false_alarm) * np.exp(np.log(silent_place) @ room.in_sector)


def sound_likelihood(room: SocialRoom, belief: np.ndarray) -> np.ndarray:
    """``P(a sound from my sector | this place's state s)`` per place, ``[..., L, S]``, the other places of
    the sector marginalised with the factored belief."""
    silent_given, silent_place = _silent_places(room, belief)
    log_silent = np.log(silent_place)
    others = np.exp((log_silent @ room.in_sector)[..., room.sector_of] - log_silent)  # the sector's other places
    return 1 - (1 - room.mic_false_alarm) * others[..., None] * silent_given


def update_sound(room: SocialRoom, belief: np.ndarray, sound: np.ndarray) -> np.ndarray:
    """Bayes' rule with the microphone array's per-sector reports ``sound[B, K]``."""
    heard = sound_likelihood(room, belief)
    by_place = sound[:, room.sector_of][..., None]
    return _normalise(belief * np.where(by_place, heard, 1 - heard))


def filter_step(room: SocialRoom, belief: np.ndarray, head: np.ndarray, observation: Observation) -> np.ndarray:
    """Predict, then update with one step's camera (unless its frame was blurred) and microphone reports."""
    predicted = predict(room, belief)
    seen = update_camera(room, predicted, head, observation.camera)
    return update_sound(room, np.where(observation.blurred[:, None, None], predicted, seen), observation.sound)


def camera_gain(room: SocialRoom, belief: np.ndarray) -> np.ndarray:
    """Expected entropy reduction (bits) of looking at each place once, ``[..., L]``: the mutual
    information between the place and the detector's report."""
    report = belief @ room.camera_likelihood  # [..., L, O]: P(report o)
    joint = belief[..., :, None] * room.camera_likelihood  # [..., L, S, O]
    posterior = joint / np.maximum(report[..., None, :], 1e-300)
    after = (report * place_entropy(np.moveaxis(posterior, -1, -2))).sum(axis=-1)
    return place_entropy(belief) - after


def window_sums(values: np.ndarray, fov: int) -> np.ndarray:
    """``[..., orientations]``: the sum of ``values[..., L]`` over the places each orientation sees."""
    cumulative = np.concatenate([np.zeros(values.shape[:-1] + (1,)), np.cumsum(values, axis=-1)], axis=-1)
    return cumulative[..., fov:] - cumulative[..., :-fov]
