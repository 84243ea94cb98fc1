"""PPO baselines on the colour-only observation and the certified controller's input set.

Variants (``--policy``, :mod:`~baselines.agents.ppo.variants`):

- ``mlp``: PPO with a memoryless MLP policy on the current colour;
- ``framestack``: PPO with an MLP over the last ``n_stack`` colours and actions (an observation
  history, ``abocd_gym.wrappers.ObservationHistory``);
- ``lstm``: RecurrentPPO (sb3-contrib) with an LSTM policy on the current colour;
- ``shielded``: MaskablePPO (sb3-contrib) on the current colour inside a certified safety shield
  for ``G !obstacle`` (:mod:`baselines.agents.shield`): the shield tracks the knowledge set of the
  abstraction online and masks every action that could leave the winning region of the
  partial-observation safety game, so training and evaluation never violate safety; PPO learns
  the liveness part;
- ``shielded-mlp``: the shielded variant without the history (the current colour and the last
  input): an ablation that separates the shield's share from the history's;
- ``belief``: PPO on the knowledge set of (cell, task-automaton state) pairs tracked online from
  the colours and the abstraction (:mod:`baselines.agents.belief`): the certified controller's
  information, no privileged input;
- ``lagrangian``: PPO-Lagrangian (:mod:`~baselines.agents.ppo.lagrangian`) on the colour
  history, trained in the cost mode; its multiplier is logged to ``lagrangian_log.csv``;
- ``privileged``: PPO with an MLP that also sees the task automaton's state
  (``abocd_gym.wrappers.AutomatonObservation``);
- ``fullstate``: PPO with an MLP on the true continuous state and the automaton state
  (``abocd_gym.wrappers.FullStateObservation``): the sanity row. The task is then fully
  observed, so a working training setup must learn it; without it no learned row can be read.

``privileged`` and ``fullstate`` are labelled *privileged* everywhere: the certified controller
never sees the automaton state of the true run or its position, only colours.

Hyperparameters (:mod:`~baselines.agents.ppo.hyper`): one setting per algorithm, used unchanged
for every variant at the same budget: PPO (and MaskablePPO) with stable-baselines3's defaults
(batch 64, 10 epochs, 2,048 samples per rollout) over 4 environments (``n_steps`` 512) and an
entropy bonus ``ent_coef`` 0.03, chosen by the recorded sweep on the full-state task in
``docs/ppo_sweep.json`` (``scripts/sweep_ppo.py``, 5 seeds on each of ``ABoCD-Tiles-v0`` and
``ABoCD-NoisyPosition-v0``: ``ent_coef`` 0.03 learned on 10 of 10 runs, 0.01 on 4 and 0, the
earlier setting, on 4; the former setting and the one-environment defaults learned nothing on
one seed); RecurrentPPO (not swept) with sb3-contrib's ``n_steps`` 128 on 4 environments, one
full-rollout minibatch of 512 and 4 epochs (sb3-contrib's batch 128 x 10 epochs ran 7x slower
on this machine, too slow for the demo), and the same ``ent_coef``.

Training (:mod:`~baselines.agents.ppo.train`) logs every training episode (return, violations,
accepting visits, satisfaction) to ``training_log.csv`` (:mod:`~baselines.agents.ppo.training_log`)
so that the violations that happen *during* training can be compared with the certified
controller's zero. A directory written by :func:`train_ppo` holds ``model.zip``, ``config.json``
(with a hash used for caching), ``training_log.csv``, ``training_summary.json`` and
``checkpoints/`` (:mod:`~baselines.agents.ppo.artefacts`).

Loading ``model.zip`` (:mod:`~baselines.agents.ppo.load`) unpickles Python code: only load
models you trained yourself or trust.

Importing this package does not import stable-baselines3 or torch; training and loading do.
"""

from baselines.agents.ppo.artefacts import TrainResult, cached_run
from baselines.agents.ppo.config import training_config
from baselines.agents.ppo.hyper import Hyper, default_hyper, fit_rollout
from baselines.agents.ppo.learned_policy import LearnedPolicy
from baselines.agents.ppo.load import TRUST_WARNING, UntrustedModelError, load_learned
from baselines.agents.ppo.observations import env_wrapper
from baselines.agents.ppo.train import train_ppo
from baselines.agents.ppo.training_log import (
    LOG_FIELDS,
    TrainingEpisode,
    TrainingSummary,
    read_training_log,
)
from baselines.agents.ppo.variants import (
    DISTANCE_SHAPING,
    ENV_SHAPING_GAMMA,
    FAIR_POLICIES,
    MASKED,
    POLICIES,
    PRIVILEGED,
    SHAPED,
    SHIELDED,
    check_policy,
    split_variant,
    training_env_kwargs,
)

__all__ = [
    "DISTANCE_SHAPING",
    "ENV_SHAPING_GAMMA",
    "FAIR_POLICIES",
    "LOG_FIELDS",
    "MASKED",
    "POLICIES",
    "PRIVILEGED",
    "SHAPED",
    "SHIELDED",
    "TRUST_WARNING",
    "Hyper",
    "LearnedPolicy",
    "TrainResult",
    "TrainingEpisode",
    "TrainingSummary",
    "UntrustedModelError",
    "cached_run",
    "check_policy",
    "default_hyper",
    "env_wrapper",
    "fit_rollout",
    "load_learned",
    "read_training_log",
    "split_variant",
    "train_ppo",
    "training_config",
    "training_env_kwargs",
]
