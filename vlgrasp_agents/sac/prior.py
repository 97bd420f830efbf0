"""Auxiliary action priors for DiscreteSAC: KL(prior || pi) added to the policy (and fusion) loss.

A prior is a K-vector per observation: either an observation key holding it, or a callable on the
observation batch (dict of (B, ...) tensors) returning (B, K). Its weight follows a schedule over training
progress, e.g. "for the first 800 episodes" as in the paper's CLIP-guided loss.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch as th

PriorFn = Callable[[dict[str, th.Tensor]], th.Tensor]
#: A prior: an observation key, or a callable on the observation batch.
PriorSource = str | PriorFn
#: A weight: constant, or a function of (num_timesteps, num_episodes).
WeightSchedule = float | Callable[[int, int], float]


@dataclass(frozen=True)
class EpisodeWindow:
    """Weight ``weight`` while fewer than ``episodes`` episodes are done, then 0."""

    weight: float = 1.0
    episodes: int = 800

    def __call__(self, num_timesteps: int, num_episodes: int) -> float:
        del num_timesteps
        return self.weight if num_episodes < self.episodes else 0.0


@dataclass(frozen=True)
class BoxSimilarityPrior:
    """CLIP-guided prior: softmax over valid boxes of ``scale`` * cos(f_v, f_l), spread to grasps through
    the box-grasp map (a grasp gets the probability of the box it belongs to)."""

    scale: float = 100.0

    def __call__(self, obs: dict[str, th.Tensor]) -> th.Tensor:
        missing = {"box_features", "text_feature", "box_mask", "box_grasp_map"} - set(obs)
        if missing:
            raise KeyError(f"BoxSimilarityPrior needs observation keys {sorted(missing)} (has {sorted(obs)})")
        boxes = th.nn.functional.normalize(obs["box_features"].float(), dim=-1)
        text = th.nn.functional.normalize(obs["text_feature"].float(), dim=-1)
        sim = self.scale * th.einsum("bnd,bd->bn", boxes, text)
        box_valid = obs["box_mask"] > 0.5
        sim = sim.masked_fill(~box_valid, th.finfo(sim.dtype).min)
        box_probs = th.softmax(sim, dim=-1) * box_valid
        return th.einsum("bn,bnk->bk", box_probs, obs["box_grasp_map"].float())


def schedule_value(schedule: WeightSchedule, num_timesteps: int, num_episodes: int) -> float:
    """Current weight of a constant or scheduled weight."""
    if callable(schedule):
        return float(schedule(num_timesteps, num_episodes))
    return float(schedule)


def evaluate_prior(source: PriorSource, obs: dict[str, th.Tensor], grasp_mask: th.Tensor) -> th.Tensor:
    """(B, K) prior restricted to valid grasps and normalised per row; a row with no mass stays zero."""
    if isinstance(source, str):
        if source not in obs:
            raise KeyError(f"prior key {source!r} is not in the observation (keys: {sorted(obs)})")
        prior = obs[source].float()
    else:
        prior = source(obs).float()
    if prior.shape != grasp_mask.shape:
        raise ValueError(f"prior must have shape {tuple(grasp_mask.shape)} (B, K), got {tuple(prior.shape)}")
    prior = prior.clamp_min(0.0) * grasp_mask
    total = prior.sum(dim=-1, keepdim=True)
    return th.where(total > 0, prior / total.clamp_min(1e-12), th.zeros_like(prior))


def kl_prior_policy(prior: th.Tensor, log_probs: th.Tensor) -> th.Tensor:
    """Mean over rows with a prior of KL(prior || pi) = sum_k p_k (log p_k - log pi_k); 0 if none."""
    has_prior = prior.sum(dim=-1) > 0
    terms = th.where(prior > 0, prior * (th.log(prior.clamp_min(1e-12)) - log_probs), th.zeros_like(prior))
    per_row = terms.sum(dim=-1)
    if not bool(has_prior.any()):
        return per_row.sum() * 0.0
    return per_row[has_prior].mean()
