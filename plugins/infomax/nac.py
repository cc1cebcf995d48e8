"""The learned infomax policy: a natural actor-critic (Peters & Schaal, "Natural Actor-Critic",
Neurocomputing 71, 2008; the thesis' reference [82]) in torch, batched over many simulated rooms.

The actor is a softmax over the head's turns, linear in features of the belief map seen from the
head: per place, its entropy and its probability of holding someone, indexed by the place's offset from
the view (so "much uncertainty two places to the left" is one weight whatever the orientation), plus a
bias. The reward of a step is the map's entropy reduction (bits).

Each iteration runs the current policy in ``rooms`` rooms for ``steps`` steps (the rooms and their maps
carry on from one iteration to the next: the task never ends) and fits the critic of Peters & Schaal:
the discounted return ``G_t`` regressed, by ridge least squares, on the compatible features
``psi_t = grad log pi(a_t | x_t)`` and the state features ``x_t`` (the baseline),

    G_t ~ psi_t . w + x_t . v.

With compatible features ``w`` is the natural gradient ``F^-1 grad J`` (Kakade 2002; Peters & Schaal
Sec. 3), so the actor steps along ``w`` by the amount whose KL divergence from the old policy, to second
order ``alpha^2 w'Fw / 2``, is ``step_kl``. Where Peters & Schaal estimate ``G_t``'s regression with
LSTD-Q(lambda) on one trajectory, here the returns are Monte-Carlo (lambda = 1) over the batch of rooms,
cut ``tail`` steps before the rollout's end (where ``discount^tail < 5 %``) so that no return is missing
more than that. Acting after training picks the policy's most probable turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.imports import lazy_module
from framework.schema import bounded
from plugins.infomax import belief as bm
from plugins.infomax.episode import advance
from plugins.infomax.policies import Actor, HeadPolicy
from plugins.infomax.room import SocialRoom

torch = lazy_module("torch")  # ~2 s to import: only when a policy is trained or acts


@dataclass
class NACConfig:
    iterations: int = bounded(80, ge=0)  # policy updates
    rooms: int = bounded(128, ge=1)  # rooms simulated side by side per iteration
    steps: int = bounded(80, ge=1)  # steps per rollout
    discount: float = bounded(0.9, ge=0, lt=1)  # of the entropy reductions (an effective horizon of 10 steps)
    step_kl: float = bounded(0.02, gt=0)  # KL divergence between successive policies
    ridge: float = bounded(1e-4, ge=0)  # the critic's ridge regularisation (relative to the features' scale)

    def __post_init__(self):
        if self.steps <= tail(self.discount):
            raise ConfigError(
                f"steps: {self.steps} must exceed {tail(self.discount)}, the steps whose return a "
                f"discount of {self.discount} leaves incomplete (raise steps or lower discount)"
            )


def tail(discount: float) -> int:
    """Steps at a rollout's end whose discounted return is incomplete by more than 5 %."""
    return math.ceil(math.log(0.05) / math.log(discount)) if 0 < discount < 1 else 0


def features(room: SocialRoom, belief: np.ndarray, head: np.ndarray) -> np.ndarray:
    """``[B, 1 + 2 W]``: a bias, then per offset from the view's first place (``W = L + orientations - 1``
    offsets) the place's entropy (a fraction of its maximum) and its presence probability; 0 off the panorama."""
    B, L = head.shape[0], room.locations
    width = L + room.orientations - 1
    offset = np.arange(L)[None, :] - head[:, None] + room.orientations - 1
    rows = np.arange(B)[:, None]
    uncertainty = np.zeros((B, width))
    uncertainty[rows, offset] = bm.place_entropy(belief) / math.log2(room.states)
    presence = np.zeros((B, width))
    presence[rows, offset] = 1 - belief[..., 0]
    return np.concatenate([np.ones((B, 1)), uncertainty, presence], axis=1)


class SoftmaxActor(Actor):
    """``pi(a | x) = softmax(x theta)``, acting on its most probable turn."""

    def __init__(self, room: SocialRoom, theta: torch.Tensor, history: tuple[float, ...]):
        self.room, self.theta, self.history = room, theta, history

    def act(self, belief, head):
        x = torch.from_numpy(features(self.room, belief, head))
        return (x @ self.theta).argmax(dim=1).numpy()


class NaturalActorCritic(HeadPolicy):
    """Natural actor-critic policy gradient (Peters & Schaal 2008), a linear-softmax actor on the belief map."""

    def __init__(self, config: NACConfig, *, rng: np.random.Generator):
        c = self.config = config
        self.tail = tail(c.discount)
        self.iterations, self.rooms, self.steps = c.iterations, c.rooms, c.steps
        self.discount, self.step_kl, self.ridge = c.discount, c.step_kl, c.ridge
        self.rng = rng

    def fit(self, room):
        rng = self.rng.spawn(1)[0]
        sampler = torch.Generator().manual_seed(int(rng.integers(2**63)))
        A = room.n_actions
        state = room.reset(self.rooms, rng)
        belief = bm.prior(room, self.rooms)
        theta = torch.zeros(features(room, belief, state.head).shape[1], A, dtype=torch.float64)
        history = []
        for _ in range(self.iterations):
            x, psi, rewards, entropies = [], [], [], []
            entropy = bm.entropy(belief)
            for _ in range(self.steps):
                x_t = torch.from_numpy(features(room, belief, state.head))
                pi = torch.softmax(x_t @ theta, dim=1)
                action = torch.multinomial(pi, 1, generator=sampler)[:, 0]
                chosen = torch.nn.functional.one_hot(action, A).to(torch.float64)
                x.append(x_t)
                psi.append((x_t[:, :, None] * (chosen - pi)[:, None, :]).flatten(1))  # grad_theta log pi(a | x)
                belief, _ = advance(room, state, belief, action.numpy(), rng)
                after = bm.entropy(belief)
                rewards.append(torch.from_numpy(entropy - after))
                entropies.append(after.mean())
                entropy = after
            history.append(float(np.mean(entropies)))
            theta = theta + self._natural_step(torch.stack(x), torch.stack(psi), torch.stack(rewards)).reshape(
                theta.shape
            )
        return SoftmaxActor(room, theta, tuple(history))

    def _natural_step(self, x: torch.Tensor, psi: torch.Tensor, rewards: torch.Tensor) -> torch.Tensor:
        """The critic's ``w`` (the natural gradient) scaled to a KL of ``step_kl``; ``x[T, B, d]``,
        ``psi[T, B, d A]``, ``rewards[T, B]``."""
        returns = torch.zeros_like(rewards)
        running = torch.zeros_like(rewards[0])
        for t in range(len(rewards) - 1, -1, -1):
            running = rewards[t] + self.discount * running
            returns[t] = running
        used = len(rewards) - self.tail
        psi_used = psi[:used].flatten(0, 1)
        design = torch.cat([psi_used, x[:used].flatten(0, 1)], dim=1)
        gram = design.T @ design / len(design)
        scale = gram.diagonal().mean()
        solution = torch.linalg.solve(
            gram + self.ridge * scale * torch.eye(len(gram), dtype=gram.dtype),
            design.T @ returns[:used].flatten() / len(design),
        )
        w = solution[: psi.shape[-1]]
        fisher_norm = w @ (psi_used.T @ (psi_used @ w)) / len(psi_used)  # w' F w with F = E[psi psi']
        if fisher_norm <= 1e-12:
            return torch.zeros_like(w)
        return w * torch.sqrt(2 * self.step_kl / fisher_norm)
