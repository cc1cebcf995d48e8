"""The simulated social room of the infomax head (thesis 1.6, "social SLAM"): B rooms at once as arrays.

The head's panorama is split into ``locations`` discrete places (Fig. 1.16, right). Each holds nobody or
one person with one of ``expressions`` facial expressions. Every step people leave, step to a
neighbouring free place, enter empty places and change expression at random (the rates below, per
place and step); present people speak now and then. The head points its camera at one of
``orientations`` and sees ``fov`` consecutive places; it turns by at most ``max_turn`` orientations a
step. A face detector reports per visible place "no face" or "a face with expression e", with a miss
rate, a false-alarm rate and an expression accuracy, unless the frame is blurred: a turn blurs it with
probability ``turn_blur`` (the saccade's motion blur; it is what makes looking elsewhere cost
something now for information later); a microphone array reports, per sector of
``mic_sector`` places, whether a sound came from there (coarse localisation, with false alarms).

The model is stateless (its parameters); a ``RoomState`` holds the B rooms' people and heads. Every
random draw comes from the generator the caller hands to ``reset``/``step``, with the same array
shapes every step, so a seeded episode is the same every time.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.schema import bounded, check_bounds, require_memory


@dataclass
class SocialRoomConfig:
    locations: int = bounded(8, ge=2)  # discrete places in the head's panorama (Fig. 1.16, right)
    fov: int = bounded(3, ge=1)  # places the camera sees at once
    max_turn: int = bounded(1, ge=1)  # orientations the head turns at most per step
    expressions: int = bounded(2, ge=1)  # facial expressions a detected face is classified into
    arrival_rate: float = bounded(0.02, ge=0, le=1)  # P(someone enters an empty place) per step
    leave_rate: float = bounded(0.02, ge=0, le=1)  # P(a person leaves) per step
    move_rate: float = bounded(0.1, ge=0, le=1)  # P(a person steps to a neighbouring place, if free) per step
    expression_rate: float = bounded(0.05, ge=0, le=1)  # P(a person's expression changes) per step
    miss_rate: float = bounded(0.2, ge=0, le=1)  # face detector: P(no detection | a face in view)
    false_alarm_rate: float = bounded(0.05, ge=0, le=1)  # face detector: P(a detection | an empty place in view)
    expression_accuracy: float = bounded(0.8, ge=0, le=1)  # P(the right expression | a detected face)
    turn_blur: float = bounded(
        0.5, ge=0, le=1
    )  # P(the camera's frame is blurred and useless | the head turned this step)
    speech_rate: float = bounded(0.05, ge=0, lt=1)  # P(a present person makes a sound) per step
    mic_sector: int = bounded(2, ge=1)  # places per microphone-array sector (its coarse localisation)
    mic_false_alarm: float = bounded(0.01, ge=0, le=1)  # P(a sound heard from a silent sector) per step
    step_seconds: float = bounded(0.5, gt=0)  # duration of one step, for the behaviour numbers in seconds

    def __post_init__(self):
        check_bounds(type(self), vars(self))  # a room sized by the runner (dp_sizes) is checked too
        if self.fov > self.locations:
            raise ConfigError(f"fov: at most locations ({self.locations}), got {self.fov}")
        if self.arrival_rate + self.leave_rate == 0:
            raise ConfigError(
                "arrival_rate: arrival_rate and leave_rate are both 0, so the room has no stationary occupancy"
            )
        # the largest table a room holds: which of its places lie in which microphone sector
        sectors = -(-self.locations // self.mic_sector)
        require_memory("locations", self.locations, sectors * (sectors + self.locations), "the place-by-sector table")


@dataclass
class RoomState:
    """B rooms: ``person[B, L]`` an id per place (0: nobody), ``expression[B, L]`` (0: nobody, else 1..E),
    ``head[B]`` the camera orientation (the first place it sees)."""

    person: np.ndarray
    expression: np.ndarray
    head: np.ndarray
    next_id: int


@dataclass
class Observation:
    """What one step's sensors report: ``camera[B, fov]`` (0 no face, e a face with expression e) for the
    places ``head .. head + fov - 1`` unless ``blurred[B]`` (the frame of a turn was useless), and
    ``sound[B, K]`` per microphone sector."""

    camera: np.ndarray
    blurred: np.ndarray
    sound: np.ndarray


class Room(ABC):
    """A room the head watches (thesis 1.5): ``reset`` draws rooms, ``step`` turns the heads and reports
    what the sensors see. Policies read its sizes (``locations``, ``fov``, ``turns``, ``n_actions``) and
    ``turn``; the runner ``describe`` and ``step_seconds``."""

    locations: int
    fov: int
    step_seconds: float

    @abstractmethod
    def describe(self) -> str:
        """One line for tables: the room's sizes."""

    @abstractmethod
    def reset(self, n_rooms: int, rng: np.random.Generator) -> RoomState:
        """``n_rooms`` rooms, heads at their start."""

    @abstractmethod
    def step(self, state: RoomState, action: np.ndarray, rng: np.random.Generator) -> Observation:
        """Turn the heads by ``action`` (indexes of the turns), let people act, observe."""


class SocialRoom(Room):
    """People entering, moving, leaving and changing expression around a head with a camera and microphones."""

    def __init__(self, config: SocialRoomConfig):
        c = config
        self.locations, self.fov, self.max_turn, self.expressions = c.locations, c.fov, c.max_turn, c.expressions
        self.arrival_rate, self.leave_rate = float(c.arrival_rate), float(c.leave_rate)
        self.move_rate, self.expression_rate = float(c.move_rate), float(c.expression_rate)
        self.miss_rate, self.false_alarm_rate = float(c.miss_rate), float(c.false_alarm_rate)
        self.expression_accuracy, self.turn_blur = float(c.expression_accuracy), float(c.turn_blur)
        self.speech_rate, self.mic_false_alarm = float(c.speech_rate), float(c.mic_false_alarm)
        self.mic_sector, self.step_seconds = c.mic_sector, float(c.step_seconds)
        locations, fov, mic_sector, max_turn, expressions = c.locations, c.fov, c.mic_sector, c.max_turn, c.expressions
        self.orientations = locations - fov + 1
        self.sectors = -(-locations // mic_sector)
        self.turns = np.arange(-max_turn, max_turn + 1)  # action i turns the head by turns[i] (clipped at the ends)
        self.states = expressions + 1  # per place: nobody, or a person with expression 1..E
        self.sector_of = np.arange(locations) // mic_sector
        self.in_sector = np.eye(self.sectors, dtype=bool)[self.sector_of]  # [L, K]: place i lies in sector k
        self.camera_likelihood = self._camera_likelihood()

    @property
    def n_actions(self) -> int:
        return len(self.turns)

    def describe(self) -> str:
        return (
            f"{self.locations} places, field of view {self.fov}, {self.expressions} expression(s), "
            f"{self.sectors} microphone sector(s), turns of up to {self.max_turn}"
        )

    def _camera_likelihood(self) -> np.ndarray:
        """``P(report o | place state s)`` as ``[S, S]``: row 0 an empty place, row e a face with expression e."""
        E = self.expressions
        table = np.zeros((self.states, self.states))
        table[0, 0] = 1 - self.false_alarm_rate
        table[0, 1:] = self.false_alarm_rate / E
        wrong = (1 - self.expression_accuracy) / (E - 1) if E > 1 else 0.0
        right = self.expression_accuracy if E > 1 else 1.0
        for e in range(1, self.states):
            table[e, 0] = self.miss_rate
            table[e, 1:] = (1 - self.miss_rate) * wrong
            table[e, e] = (1 - self.miss_rate) * right
        return table

    def occupancy(self) -> float:
        """The stationary probability ``o`` that a place is occupied, moves aside: leaving then entering,
        ``o = o (1 - leave) + (1 - o (1 - leave)) arrival``."""
        a, l = self.arrival_rate, self.leave_rate
        return a / (a + l - a * l)

    def turn(self, head: np.ndarray, action: np.ndarray) -> np.ndarray:
        return np.clip(head + self.turns[action], 0, self.orientations - 1)

    def visible(self, head: np.ndarray) -> np.ndarray:
        """``bool[B, L]``: the places each head sees."""
        place = np.arange(self.locations)
        return (place >= head[:, None]) & (place < head[:, None] + self.fov)

    # ------------------------------------------------------------------------------------ simulation
    def reset(self, n_rooms: int, rng: np.random.Generator) -> RoomState:
        """``n_rooms`` rooms drawn from the stationary occupancy, heads at random orientations."""
        occupied = rng.random((n_rooms, self.locations)) < self.occupancy()
        expression = np.where(occupied, rng.integers(1, self.states, (n_rooms, self.locations)), 0)
        person = np.zeros((n_rooms, self.locations), dtype=np.int64)
        person[occupied] = np.arange(1, occupied.sum() + 1)
        head = rng.integers(0, self.orientations, n_rooms)
        return RoomState(person, expression, head, int(occupied.sum()) + 1)

    def step(self, state: RoomState, action: np.ndarray, rng: np.random.Generator) -> Observation:
        """Turn the heads (action indexes ``turns``), let people act, and report what the sensors see."""
        head = self.turn(state.head, np.asarray(action))
        turned, state.head = head != state.head, head
        self._people(state, rng)
        return self._observe(state, turned, rng)

    def _people(self, state: RoomState, rng: np.random.Generator) -> None:
        """One step of the people: leave, move left then right (into places free before the move), enter,
        change expression (the order the belief's prediction step follows)."""
        B, L = state.person.shape
        person, expression = state.person, state.expression
        gone = (person > 0) & (rng.random((B, L)) < self.leave_rate)
        person[gone], expression[gone] = 0, 0
        choice = rng.random((B, L))  # < move/2: left, < move: right; it travels with its person
        half = self.move_rate / 2
        for step, chosen in ((-1, lambda u: u < half), (1, lambda u: (u >= half) & (u < self.move_rate))):
            src = slice(1, L) if step < 0 else slice(0, L - 1)
            dst = slice(0, L - 1) if step < 0 else slice(1, L)
            moves = (person[:, src] > 0) & (person[:, dst] == 0) & chosen(choice[:, src])
            for array in (person, expression, choice):
                array[:, dst] = np.where(moves, array[:, src], array[:, dst])
                array[:, src] = np.where(moves, 0, array[:, src])
        enter_draw, enter_expression = rng.random((B, L)), rng.integers(1, self.states, (B, L))
        enters = (person == 0) & (enter_draw < self.arrival_rate)
        person[enters] = state.next_id + np.arange(enters.sum())
        state.next_id += int(enters.sum())
        expression[enters] = enter_expression[enters]
        change_draw, change_by = rng.random((B, L)), rng.integers(1, max(self.expressions, 2), (B, L))
        changes = (person > 0) & (change_draw < self.expression_rate) & (self.expressions > 1)
        expression[changes] = (expression[changes] - 1 + change_by[changes]) % self.expressions + 1

    def _observe(self, state: RoomState, turned: np.ndarray, rng: np.random.Generator) -> Observation:
        B, L = state.person.shape
        places = state.head[:, None] + np.arange(self.fov)
        truth = np.take_along_axis(state.expression, places, axis=1)
        cumulative = np.cumsum(self.camera_likelihood, axis=1)[truth]  # [B, fov, S]
        camera = np.minimum((rng.random((B, self.fov, 1)) >= cumulative).sum(axis=2), self.states - 1)
        blurred = turned & (rng.random(B) < self.turn_blur)
        speaking = (state.person > 0) & (rng.random((B, L)) < self.speech_rate)
        heard = (speaking.astype(np.int64) @ self.in_sector) > 0
        sound = heard | (rng.random((B, self.sectors)) < self.mic_false_alarm)
        return Observation(np.where(blurred[:, None], 0, camera), blurred, sound)
