"""Policies for discrete SAC over a variable set of grasps.

The observation is the encoded layout (``box_features``, ``text_feature``, ``box_positions``, ``box_mask``,
``grasps``, ``grasp_mask``, ...). The VLG fusion turns it into one feature per grasp; the actor and each
critic are small MLPs applied to every grasp feature, so the number of logits / Q-values follows K. The
fusion is shared by actor and critics; its target copy sits beside the target critics.
"""

from __future__ import annotations

import copy
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from vlgrasp_agents.common.masks import masked_argmax, masked_categorical, sample_from_probs
from vlgrasp_agents.fusion import FusionOutput, VLGFusion

#: Keys the policy reads, with their expected rank (without the batch axis).
REQUIRED_KEYS: dict[str, int] = {
    "box_features": 2,
    "text_feature": 1,
    "box_positions": 2,
    "box_mask": 1,
    "grasps": 2,
    "grasp_mask": 1,
}
#: The layout of a policy whose fusion trains its own encoder (``fusion_class.reads_pixels``): crops and
#: instruction embeddings in place of the two feature keys (:mod:`vlgrasp_agents.encoders.in_policy`).
PIXEL_KEYS: dict[str, int] = {
    "box_crops": 4,
    "text_embedding": 1,
    **{k: v for k, v in REQUIRED_KEYS.items() if k not in ("box_features", "text_feature")},
}


def check_observation_space(
    observation_space: spaces.Space, action_space: spaces.Space, pixels: bool = False
) -> tuple[int, int, int]:
    """Validate the encoded layout (``pixels``: the in-policy encoder's) and return (N_max, K_max, D),
    D being the feature length (``pixels``: the text embedding's); errors name the offending key."""
    if not isinstance(observation_space, spaces.Dict):
        raise ValueError(f"DiscreteSAC needs a Dict observation space, got {observation_space}")
    if not isinstance(action_space, spaces.Discrete):
        raise ValueError(f"DiscreteSAC needs a Discrete action space, got {action_space}")
    wrapper = "PixelObservationEncoder" if pixels else "EncodeObservation"
    for key, rank in (PIXEL_KEYS if pixels else REQUIRED_KEYS).items():
        if key not in observation_space.spaces:
            raise ValueError(
                f"observation space lacks key {key!r} (has {sorted(observation_space.spaces)}); "
                f"wrap the env with FixedSizeObservation and {wrapper}"
            )
        shape = observation_space.spaces[key].shape
        if shape is None or len(shape) != rank:
            raise ValueError(f"observation key {key!r} must have rank {rank}, got shape {shape}")
    if pixels:
        n_max = observation_space["box_crops"].shape[0]  # type: ignore[index]
        (dim,) = observation_space["text_embedding"].shape  # type: ignore[misc]
    else:
        n_max, dim = observation_space["box_features"].shape  # type: ignore[misc]
    k_max, grasp_dim = observation_space["grasps"].shape  # type: ignore[misc]
    expected = {
        **({} if pixels else {"text_feature": (dim,)}),
        "box_positions": (n_max, 3),
        "box_mask": (n_max,),
        "grasp_mask": (k_max,),
    }
    for key, want in expected.items():
        got = observation_space[key].shape
        if got != want:
            raise ValueError(f"observation key {key!r} has shape {got}, expected {want}")
    if int(action_space.n) != k_max:
        raise ValueError(f"action space Discrete({action_space.n}) must equal K_max = {k_max} (grasps rows)")
    del grasp_dim
    return int(n_max), int(k_max), int(dim)


def _head(in_dim: int, net_arch: list[int], activation_fn: type[nn.Module]) -> nn.Sequential:
    layers: list[nn.Module] = []
    last = in_dim
    for size in net_arch:
        layers += [nn.Linear(last, size), activation_fn()]
        last = size
    layers.append(nn.Linear(last, 1))
    return nn.Sequential(*layers)


class GraspActor(nn.Module):
    """Per-grasp logit head."""

    optimizer: th.optim.Optimizer

    def __init__(self, width: int, net_arch: list[int], activation_fn: type[nn.Module]) -> None:
        super().__init__()
        self.net = _head(width, net_arch, activation_fn)

    def forward(self, features: th.Tensor) -> th.Tensor:
        return self.net(features).squeeze(-1)


class GraspCritic(nn.Module):
    """``n_critics`` per-grasp Q heads; returns a tuple of (B, K) Q tables."""

    optimizer: th.optim.Optimizer

    def __init__(
        self, width: int, net_arch: list[int], activation_fn: type[nn.Module], n_critics: int
    ) -> None:
        super().__init__()
        self.q_networks = nn.ModuleList(_head(width, net_arch, activation_fn) for _ in range(n_critics))

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, ...]:
        return tuple(q(features).squeeze(-1) for q in self.q_networks)


class DiscreteSACPolicy(BasePolicy):
    """VLG fusion + per-grasp actor + twin per-grasp critics, with target copies of fusion and critics.

    :param net_arch: hidden sizes of the actor and of each critic head (applied per grasp).
    :param fusion_class: the per-grasp feature module (SB3's ``features_extractor_class`` idea): called as
        ``fusion_class(feature_dim, grasp_dim=..., **fusion_kwargs)``, it must have a ``width`` attribute and
        return a :class:`~vlgrasp_agents.fusion.FusionOutput` from the same arguments as ``VLGFusion``, so
        baselines plug in other fusions without a new algorithm class.
    :param fusion_kwargs: passed to ``fusion_class`` (for ``VLGFusion``: width, heads, layers, mode...).
        A ``fusion_class`` with ``reads_pixels = True`` (:class:`~vlgrasp_agents.encoders.in_policy.
        InPolicyEncoderFusion`) is given ``box_crops`` and ``text_embedding`` in place of the features.
    :param n_critics: number of Q heads (2 = clipped double Q).
    """

    actor: GraspActor
    critic: GraspCritic
    critic_target: GraspCritic
    fusion: nn.Module
    fusion_target: nn.Module
    fusion_optimizer: th.optim.Optimizer
    grasp_dim: int

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        lr_schedule: Schedule,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        fusion_kwargs: dict[str, Any] | None = None,
        fusion_class: type[nn.Module] = VLGFusion,
        n_critics: int = 2,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            normalize_images=False,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
        )
        self.n_boxes, self.n_grasps, self.feature_dim = check_observation_space(
            observation_space, action_space, pixels=bool(getattr(fusion_class, "reads_pixels", False))
        )
        self.grasp_dim = int(observation_space["grasps"].shape[-1])  # type: ignore[index]
        self.net_arch = [256] if net_arch is None else list(net_arch)
        self.activation_fn = activation_fn
        self.fusion_kwargs = dict(fusion_kwargs or {})
        self.fusion_class = fusion_class
        self.n_critics = n_critics
        self._build(lr_schedule)

    def _build(self, lr_schedule: Schedule) -> None:
        grasp_dim = self.grasp_dim
        self.fusion = self.fusion_class(self.feature_dim, grasp_dim=grasp_dim, **self.fusion_kwargs)
        width = int(getattr(self.fusion, "width"))  # noqa: B009 (a protocol attribute of any fusion_class)
        self.actor = GraspActor(width, self.net_arch, self.activation_fn)
        self.critic = GraspCritic(width, self.net_arch, self.activation_fn, self.n_critics)
        self.fusion_target = copy.deepcopy(self.fusion)
        self.critic_target = copy.deepcopy(self.critic)
        for module in (self.fusion_target, self.critic_target):
            module.requires_grad_(False)
            module.train(False)
        self.actor.optimizer = self._optimizer(self.actor, lr_schedule)
        self.critic.optimizer = self._optimizer(self.critic, lr_schedule)
        self.fusion_optimizer = self._optimizer(self.fusion, lr_schedule)

    def _optimizer(self, module: nn.Module, lr_schedule: Schedule) -> th.optim.Optimizer:
        return self.optimizer_class(  # type: ignore[call-arg]
            module.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    @property
    def optimizers(self) -> list[th.optim.Optimizer]:
        """Actor head, critic heads, shared fusion (one per parameter group, all stepped every update)."""
        return [self.actor.optimizer, self.critic.optimizer, self.fusion_optimizer]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.pop("normalize_images", None)  # fixed to False here, not a constructor argument
        data.update(
            dict(
                net_arch=self.net_arch,
                activation_fn=self.activation_fn,
                fusion_kwargs=self.fusion_kwargs,
                fusion_class=self.fusion_class,
                n_critics=self.n_critics,
                lr_schedule=self._dummy_schedule,
            )
        )
        return data

    def set_training_mode(self, mode: bool) -> None:
        self.fusion.train(mode)
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode

    # -- forward pieces -------------------------------------------------------------------------------

    @property
    def reads_pixels(self) -> bool:
        """Whether the fusion trains its own encoder on crops (the pixel layout)."""
        return bool(getattr(self.fusion, "reads_pixels", False))

    @staticmethod
    def grasp_mask(obs: PyTorchObs) -> th.Tensor:
        """Boolean (B, K) mask of real grasps from the observation batch."""
        assert isinstance(obs, dict)
        return obs["grasp_mask"] > 0.5

    def fuse(self, obs: PyTorchObs, target: bool = False, need_weights: bool = False) -> FusionOutput:
        """Per-grasp features from the online (or target) fusion."""
        assert isinstance(obs, dict), "DiscreteSACPolicy needs Dict observations"
        fusion = self.fusion_target if target else self.fusion
        extra = (
            {"box_grasp_map": obs["box_grasp_map"].float()}
            if getattr(fusion, "owner_attention", False)
            else {}
        )
        boxes, text = (
            (obs["box_crops"], obs["text_embedding"].float())
            if self.reads_pixels
            else (obs["box_features"].float(), obs["text_feature"].float())
        )
        return fusion(
            boxes,
            text,
            obs["box_positions"].float(),
            obs["box_mask"] > 0.5,
            obs["grasps"].float(),
            self.grasp_mask(obs),
            need_weights=need_weights,
            **extra,
        )

    def action_distribution(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """Masked (probs, log_probs) of the current policy, both (B, K) and zero on padded grasps."""
        logits = self.actor(self.fuse(obs).features)
        return masked_categorical(logits, self.grasp_mask(obs))

    def attention(self, obs: PyTorchObs) -> th.Tensor:
        """Grasp-to-box attention weights (B, K, N) of the online fusion, for inspection and figures."""
        out = self.fuse(obs, need_weights=True)
        assert out.attention is not None
        return out.attention

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        mask = self.grasp_mask(observation)
        logits = self.actor(self.fuse(observation).features)
        if deterministic:
            return masked_argmax(logits, mask)
        probs, _ = masked_categorical(logits, mask)
        return sample_from_probs(probs)


#: SB3-style aliases, so ``DiscreteSAC("MultiInputPolicy", env)`` works as users expect.
VLGPolicy = DiscreteSACPolicy
MultiInputPolicy = DiscreteSACPolicy
