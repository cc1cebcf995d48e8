"""Infomax control of the social-SLAM robot head (thesis 1.6): a simulated room of people (``room``),
the head policies (``head_policy``: random, greedy one-step infomax, exact DP, natural actor-critic) and
the runner comparing them (``infomax``)."""

from framework.hookspecs import hookimpl
from plugins.infomax.dp import DPConfig, DynamicProgramming
from plugins.infomax.nac import NACConfig, NaturalActorCritic
from plugins.infomax.policies import GreedyPolicy, HeadPolicy, RandomPolicy
from plugins.infomax.room import Room, SocialRoom, SocialRoomConfig


@hookimpl
def register_kinds(register):
    register("room", Room)
    register("head_policy", HeadPolicy)


@hookimpl
def register_components(register):
    register(
        "room",
        "social_room",
        SocialRoom,
        SocialRoomConfig,
        "people entering, moving, leaving and changing expression around a head with a camera and microphones",
    )
    register("head_policy", "random", RandomPolicy, None, "turns uniformly at random")
    register("head_policy", "greedy", GreedyPolicy, None, "one-step infomax: the view expected to be most informative")
    register(
        "head_policy",
        "dp",
        DynamicProgramming,
        DPConfig,
        "exact finite-horizon dynamic programming on the belief MDP; refuses rooms beyond max_beliefs",
    )
    register(
        "head_policy",
        "nac",
        NaturalActorCritic,
        NACConfig,
        "natural actor-critic policy gradient (Peters & Schaal 2008), linear softmax on the belief map, in torch",
    )
