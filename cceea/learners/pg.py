"""Policy gradient (the paper's learner): one Gaussian policy per rover on the genomes' MLP.

docs/design.md#learners. Rover r's policy is ``a ~ N(mu_r(s), diag(sigma_r^2))``: ``mu_r`` is the MLP of
:mod:`domains.rover.rollout` with the rover's weights ``params[r]`` (one genome, the GA's layout) and
``sigma_r = exp(log_sigma_r)`` one learned standard deviation per action axis, independent of the state
(initially ``noise``, kept within [``min_noise``, 1]: an action beyond [0, 1] is clipped, so noise wider
than the action range explores nothing more). One update:

1. ``ask``: ``episodes_per_update`` copies of every rover's policy; episode e is the team of every rover's
   copy e, played on the generation's world with fresh noise (``exploration()``: the map draws it from the
   ``EXPLORE`` stream per episode and records observations and actions; :mod:`domains.rover.rollout`);
2. the shaped rewards: each rover's reward of the episode from the team kernel, exactly as for the GA (G, D,
   or Algorithm 1's D++ with any selector, which learns from the episodes' stepping stones);
   ``credit: episode`` pays it at the episode's end, so every step's return is the episode reward;
   ``credit: step`` pays the per-step increments that sum to it (``domains.rover.pettingzoo``'s
   ``reward_timing="step"``), and a step's return is the reward-to-go;
3. advantages: return minus a per-rover baseline, the mean return over the batch (per step for
   ``credit: step``), optionally divided by the rover's standard deviation of advantages
   (``normalize``);
4. ``tell``: ``algorithm: reinforce`` takes one step along ``mean(A grad log pi)``; ``algorithm: ppo`` takes
   ``epochs`` passes over the batch in ``minibatches`` shuffled minibatches (shuffled from the generation's
   generator), each a step along the gradient of PPO's clipped surrogate (``clip``). ``entropy`` adds the
   gradient of ``entropy * H(pi)`` (it moves only log sigma). The step is Adam's (beta1 0.9, beta2 0.999,
   eps 1e-8, bias-corrected; Kingma and Ba's defaults) or plain gradient ascent (``optimizer: sgd``).

The champion is the mean policy (no noise), ``params``. The defaults (REINFORCE, 10 episodes an update, step
size 0.01, initial noise 1.0) come from the tuning sweeps ``runs/study/pg_tuning.yaml`` and
``runs/study/pg_tuning_batch.yaml`` (REPRODUCTION.md, "The policy gradient's defaults"). The gradient is
computed by hand in numba (:mod:`cceea.learners._pg_kernels`) and checked against finite differences in the
tests. Under ``kernel.precision: fast`` the episodes play the fast team pass (the exp of
:mod:`domains.fastexp`, each output within a few 1e-16 of exact) and the update recomputes that same pass
(PPO's later minibatches, and its probability ratio), so the gradient differentiates what was played.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.learners._pg_kernels import adam_ascent_into, log_probs_into, surrogate_gradient_into
from cceea.learners.base import (
    Experience,
    Exploration,
    Learner,
    LearnerError,
    LearnerShare,
    StateArray,
    check_count_at_least,
    check_fitness,
    check_non_negative,
    check_positive,
)
from cceea.loop.streams import Stream, generator
from cfselectors.base import Option, OptionError, check_choice, declare_options
from domains.fastexp import exp_elementwise
from domains.rover import PolicyLayout, policy_layout

__all__ = ["PGLearner", "PGShare", "PG_OPTIONS", "ADAM_BETAS", "ADAM_EPS", "advantages"]

#: Adam's constants (Kingma and Ba, 2015); the step size is ``learning_rate``.
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8
MAX_NOISE = 1.0


def _flag(name: str, value: Any, n_rovers: int, n_types: int) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise OptionError(f"{name}: must be true or false, got {value!r}")
    return bool(value)


def _noise(name: str, value: Any, n_rovers: int, n_types: int) -> float:
    v = check_positive(name, value)
    if v > MAX_NOISE:
        raise OptionError(f"{name}: must lie in (0, {MAX_NOISE}] (actions are clipped to [0, 1]), got {value!r}")
    return v


def _ppo(o: Mapping[str, Any]) -> bool:
    return o["algorithm"] == "ppo"


PG_OPTIONS = declare_options(
    Option("algorithm", "reinforce", check_choice("reinforce", "ppo"),
           "reinforce: one step along mean(A grad log pi) per batch; ppo: the clipped surrogate, several epochs"),
    Option("episodes_per_update", 10, check_count_at_least(2),
           "episodes (teams of the current policies) per update: the batch"),
    Option("learning_rate", 0.01, check_positive, "the optimizer's step size"),
    Option("optimizer", "adam", check_choice("adam", "sgd"), "adam (beta1 0.9, beta2 0.999, eps 1e-8) or plain "
           "gradient ascent"),
    Option("credit", "episode", check_choice("episode", "step"),
           "episode: the shaped reward at the episode's end; step: its per-step increments, with reward-to-go"),
    Option("noise", 1.0, _noise, "initial standard deviation of the action noise, per axis (actions lie in [0, 1])"),
    Option("learn_noise", True, _flag, "learn log sigma by its gradient (else the noise stays at its initial value)"),
    Option("min_noise", 0.01, _noise, "the smallest standard deviation learning may reach",
           active=lambda o: o["learn_noise"]),
    Option("entropy", 0.0, check_non_negative, "coefficient of the entropy bonus (moves log sigma only)",
           active=lambda o: o["learn_noise"]),
    Option("normalize", True, _flag, "divide each rover's advantages by their standard deviation over the batch"),
    Option("epochs", 4, check_count_at_least(1), "passes over each batch (ppo)", active=_ppo),
    Option("minibatches", 4, check_count_at_least(1), "minibatches per pass, shuffled per rover (ppo)", active=_ppo),
    Option("clip", 0.2, check_positive, "PPO's clipping range of the probability ratio", active=_ppo),
)


@dataclass
class PGShare(LearnerShare):
    """The policies (N, G), which every candidate of the next ``ask`` copies."""

    params: np.ndarray
    episodes: int

    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None, ahead: Any = None) -> np.ndarray:
        return np.repeat(self.params[:, None, :], self.episodes, axis=1)


def advantages(experience: Experience, credit: str, normalize: bool) -> np.ndarray:
    """Advantages (N, T * S) per rover, sample ``e * S + t`` being step t of episode e.

    Returns: the episode reward (``credit: episode``) or the reward-to-go (``step``); baseline: the mean
    return over the batch's episodes (per step for ``step``); ``normalize`` divides by the rover's standard
    deviation of advantages (when it is not 0).
    """
    n_episodes, n_steps, n_rovers = experience.actions.shape[:3]
    if credit == "step":
        if experience.to_go is None:
            raise LearnerError("credit step: the experience holds no rewards-to-go")
        returns = experience.to_go  # (T, S, N)
    else:
        returns = np.broadcast_to(experience.rewards[:, None, :], (n_episodes, n_steps, n_rovers))
    adv = returns - returns.mean(axis=0, keepdims=True)
    adv = np.ascontiguousarray(adv.transpose(2, 0, 1).reshape(n_rovers, n_episodes * n_steps))
    if normalize:
        std = adv.std(axis=1, keepdims=True)
        adv = np.divide(adv, std, out=np.zeros_like(adv), where=std > 0)
    return adv


class PGLearner(Learner):
    """Policy gradient, REINFORCE or PPO (module docstring). State: ``params`` (N, G), ``log_sigma`` (N, 2)
    and the optimizer's moments."""

    name = "pg"
    options = PG_OPTIONS
    explores = True
    state_arrays = (StateArray("params"), StateArray("log_sigma", ("n_rovers", 2)),
                    StateArray("m_params"), StateArray("v_params"),  # Adam's moments
                    StateArray("m_log_sigma", ("n_rovers", 2)), StateArray("v_log_sigma", ("n_rovers", 2)))
    state_counters = ("optimizer_steps",)

    @classmethod
    def check_options(cls, o: Mapping[str, Any]) -> None:
        if o["learn_noise"] and o["min_noise"] > o["noise"]:
            raise LearnerError(f"min_noise: {o['min_noise']} exceeds the initial noise {o['noise']}")
        if o["algorithm"] == "ppo" and o["minibatches"] > o["episodes_per_update"]:
            raise LearnerError(f"minibatches: {o['minibatches']} minibatches exceed the {o['episodes_per_update']} "
                               "episodes of a batch (episodes_per_update)")

    def __init__(self, n_rovers: int, n_genes: int, **kwargs: Any):
        super().__init__(n_rovers, n_genes, **kwargs)
        self.params = generator(self.seed, Stream.INIT).normal(0.0, self.init_sigma, (self.n_rovers, self.n_genes))
        self.log_sigma = np.full((self.n_rovers, 2), math.log(self.options["noise"]))
        self.m_params, self.v_params = np.zeros_like(self.params), np.zeros_like(self.params)
        self.m_log_sigma, self.v_log_sigma = np.zeros_like(self.log_sigma), np.zeros_like(self.log_sigma)
        self.optimizer_steps = 0
        self._experience: Experience | None = None

    @property
    def n_candidates(self) -> int:
        return self.options["episodes_per_update"]

    def exploration(self) -> Exploration:
        return Exploration(exp_elementwise(self.log_sigma), step_credit=self.options["credit"] == "step")

    def observe(self, experience: Experience) -> None:
        if not isinstance(experience, Experience):
            raise LearnerError(f"observe: expected an Experience, got {type(experience).__name__}")
        n, m = self.n_rovers, self.n_candidates
        if experience.rewards.shape != (m, n) or experience.actions.shape[0] != m or \
                experience.actions.shape[2:] != (n, 2) or experience.obs.shape[:3] != experience.actions.shape[:3]:
            raise LearnerError(f"observe: the experience must hold {m} episodes of {n} rovers, got rewards of shape "
                               f"{experience.rewards.shape} and actions of shape {experience.actions.shape}")
        if self.options["credit"] == "step" and experience.to_go is None:
            raise LearnerError("observe: credit step needs the rewards-to-go (Exploration.step_credit)")
        self._experience = experience

    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        check_fitness(fitness, self.n_rovers, self.n_candidates)
        if self._experience is None:
            raise LearnerError("tell: pg learns from the episodes' experience; call observe(experience) first")
        exp, self._experience = self._experience, None
        o = self.options
        layout = _layout(self.n_genes, exp.obs.shape[3], exp.activations.shape[3])
        # samples i = e * S + t: the episodes' own arrays, reshaped without a copy
        obs, activations, means, actions = (_samples(getattr(exp, k)) for k in ("obs", "activations", "means",
                                                                               "actions"))
        adv = advantages(exp, o["credit"], o["normalize"])
        n_samples = adv.shape[1]
        grad, grad_ls = np.empty_like(self.params), np.empty_like(self.log_sigma)
        logp_old = np.empty((self.n_rovers, n_samples))
        clip = o["clip"] if o["algorithm"] == "ppo" else -1.0
        if o["algorithm"] == "ppo":
            log_probs_into(means, actions, self.log_sigma, logp_old)
            order = np.broadcast_to(np.arange(n_samples), (self.n_rovers, n_samples))
            # a minibatch is a set of samples: read in memory order (a sum in a fixed order all the same)
            batches = [np.sort(index, axis=1) for _ in range(o["epochs"])
                       for index in np.array_split(rng.permuted(order, axis=1), o["minibatches"], axis=1)]
        else:
            batches = [np.ascontiguousarray(np.broadcast_to(np.arange(n_samples), (self.n_rovers, n_samples)))]
        for k, index in enumerate(batches):
            # the first step's weights played the episodes: their recorded forward pass stands in
            surrogate_gradient_into(self.params, layout, self.log_sigma, obs, actions, activations, means, k == 0, adv,
                                    logp_old, index, clip, grad, grad_ls, exp.fast)
            self._step(grad, grad_ls)
        self.generation += 1

    def _step(self, grad: np.ndarray, grad_log_sigma: np.ndarray) -> None:
        """One optimizer step of gradient ascent on the params and (when learned) log sigma."""
        o = self.options
        self.optimizer_steps += 1
        if o["learn_noise"]:
            grad_log_sigma = grad_log_sigma + o["entropy"]  # d H / d log sigma_k = 1 per axis
        pairs = [("params", grad)] + ([("log_sigma", grad_log_sigma)] if o["learn_noise"] else [])
        for name, g in pairs:
            value = getattr(self, name)
            if o["optimizer"] == "adam":
                b1, b2 = ADAM_BETAS
                adam_ascent_into(value, g, getattr(self, "m_" + name), getattr(self, "v_" + name),
                                 o["learning_rate"], b1, b2, 1.0 - b1 ** self.optimizer_steps,
                                 1.0 - b2 ** self.optimizer_steps, ADAM_EPS)
            else:
                value += o["learning_rate"] * g
        if o["learn_noise"]:
            np.clip(self.log_sigma, math.log(o["min_noise"]), math.log(MAX_NOISE), out=self.log_sigma)

    def center(self) -> np.ndarray:
        """The mean policies (no noise), which play the episodes; the champion."""
        return self.params.copy()

    def share(self) -> PGShare:
        return PGShare(self.params.copy(), self.n_candidates)

    def forget_pending(self) -> None:
        self._experience = None


def _samples(a: np.ndarray) -> np.ndarray:
    """(T, S, N, ...) episodes as (T * S, N, ...) samples, sample ``e * S + t``."""
    return np.ascontiguousarray(a.reshape(a.shape[0] * a.shape[1], *a.shape[2:]))


def _layout(n_genes: int, n_in: int, n_hidden: int) -> PolicyLayout:
    """The genome layout of an MLP with ``n_in`` inputs and ``n_hidden`` units (the domain's
    :class:`~domains.rover.PolicyLayout`); LearnerError unless it has ``n_genes`` weights."""
    layout = policy_layout(n_in, n_hidden)
    if layout.length != n_genes:
        raise LearnerError(f"tell: the experience's {n_in} inputs and {n_hidden} hidden units do not make the "
                           f"learner's {n_genes} genes")
    return layout
