"""Gymnasium environments of evlc-sim (``docs/gym.md``), registered on import.

* ``evlc_sim/Replay-v0`` (:class:`~evlc_sim.gym.replay.ReplayEnv`): a recorded sequence, real E-VLC or
  synthetic, window by window; the action is a pose estimate, the reward minus its L1 location error.
* ``evlc_sim/Active-v0`` (:class:`~evlc_sim.gym.active.ActiveEnv`): a live synthetic episode whose camera
  moves by the actions' twists.
* :class:`~evlc_sim.gym.agent.ReferenceAgent`: the pipeline of ``evlc-sim localize`` as a policy.

Example::

    import gymnasium
    import evlc_sim.gym  # registers the ids

    env = gymnasium.make("evlc_sim/Replay-v0", sequence="path/to/sequence")
"""

from __future__ import annotations

import gymnasium

from .active import ActiveConfig, ActiveEnv
from .agent import ReferenceAgent, run_reference
from .replay import ReplayConfig, ReplayEnv
from .spaces import (
    LABEL_PAD,
    EventPacker,
    action_pose,
    observed_events,
    pack_annotations,
    pack_labels,
    pose_action,
    pose_action_space,
)
from .trajectory import TwistTrajectory

NAMESPACE = "evlc_sim"
REPLAY_ID = f"{NAMESPACE}/Replay-v0"
ACTIVE_ID = f"{NAMESPACE}/Active-v0"


def _register() -> None:
    if REPLAY_ID not in gymnasium.registry:
        gymnasium.register(id=REPLAY_ID, entry_point="evlc_sim.gym.replay:ReplayEnv")
    if ACTIVE_ID not in gymnasium.registry:
        gymnasium.register(id=ACTIVE_ID, entry_point="evlc_sim.gym.active:ActiveEnv")


_register()

__all__ = ["REPLAY_ID", "ACTIVE_ID", "LABEL_PAD", "ActiveConfig", "ActiveEnv", "ReferenceAgent",
           "ReplayConfig", "ReplayEnv", "EventPacker", "TwistTrajectory", "action_pose", "observed_events",
           "pack_annotations",
           "pack_labels", "pose_action", "pose_action_space", "run_reference"]
