"""The encoder trained with the policy (the w/o-pretraining ablation): stored crops, gradients, files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from vlgrasp_agents.encoders.in_policy import (
    IN_POLICY_ENCODER,
    InPolicyEncoderFusion,
    PixelObservationEncoder,
)
from vlgrasp_agents.sac.agent import SACGraspAgent
from vlgrasp_agents.sac.policies import DiscreteSACPolicy
from vlgrasp_agents.training import ConfigError, load_config, train
from vlgrasp_agents.training.setup import build_model, make_training_env
from vlgrasp_env.wrappers import encode_instruction

TEXT_DIM = 6


def fake_text(texts: list[str]) -> th.Tensor:
    """A stand-in sentence model: the length and a few character codes, normalised."""
    rows = [[len(t), *(ord(c) for c in (t + "      ")[: TEXT_DIM - 1])] for t in texts]
    return th.nn.functional.normalize(th.tensor(rows, dtype=th.float32), dim=-1)


def padded_observation(n_max: int = 4, real: int = 2, k_max: int = 5) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    crops = np.zeros((n_max, 64, 64, 3), np.uint8)
    crops[:real] = rng.integers(0, 256, (real, 64, 64, 3), dtype=np.uint8)
    return {
        "crops": crops,
        "instruction": encode_instruction("give me the banana", 64),
        "box_positions": np.zeros((n_max, 3), np.float32),
        "box_mask": np.array([1] * real + [0] * (n_max - real), np.float32),
        "grasps": np.tile(np.array([0, 0, 0.05, 0, 0, 0, 1], np.float32), (k_max, 1)),
        "grasp_mask": np.ones(k_max, np.float32),
        "box_grasp_map": np.zeros((n_max, k_max), np.float32),
    }


def space_of(obs: dict[str, np.ndarray]) -> spaces.Dict:
    dtype = {k: np.uint8 if v.dtype == np.uint8 else np.float32 for k, v in obs.items()}
    return spaces.Dict({k: spaces.Box(0, 255, v.shape, dtype[k]) for k, v in obs.items()})


def test_stored_states_hold_resized_crops_of_real_boxes_and_the_frozen_text_embedding() -> None:
    transform = PixelObservationEncoder(fake_text, image_size=16, text_dim=TEXT_DIM)
    obs = padded_observation()
    (out,) = transform.encode_batch([obs])
    assert "crops" not in out and "instruction" not in out
    assert out["box_crops"].shape == (4, 16, 16, 3) and out["box_crops"].dtype == np.uint8
    assert out["box_crops"][:2].any() and not out["box_crops"][2:].any()
    np.testing.assert_allclose(out["text_embedding"], fake_text(["give me the banana"])[0].numpy())
    space = space_of(obs)
    assert transform.space(space)["box_crops"].shape == (4, 16, 16, 3)
    with pytest.raises(ValueError, match="image_size"):
        PixelObservationEncoder(fake_text, image_size=4)


def test_the_fusion_trains_its_encoder_and_a_frozen_encoder_policy_refuses_crops() -> None:
    transform = PixelObservationEncoder(fake_text, image_size=16, text_dim=TEXT_DIM)
    obs = padded_observation()
    space = transform.space(space_of(obs))
    action_space = spaces.Discrete(5)
    kwargs = {
        "width": 16,
        "heads": 2,
        "grasp_hidden": 16,
        "position_hidden": 16,
        "encoder_config": {
            "dim": 16,
            "image": {"input_size": 16, "stem_width": 4, "widths": [8], "out_dim": 16},
        },
    }
    policy = DiscreteSACPolicy(
        space, action_space, lambda _: 1e-2, fusion_class=InPolicyEncoderFusion, fusion_kwargs=kwargs
    )
    assert policy.reads_pixels
    batch = {k: th.as_tensor(v).unsqueeze(0) for k, v in transform.encode_batch([obs])[0].items()}
    before = [p.detach().clone() for p in policy.fusion.encoder.image_tower.parameters()]
    probs, _ = policy.action_distribution(batch)
    loss = -(probs[0, 0] + policy.critic(policy.fuse(batch).features)[0][0, 0])
    policy.fusion_optimizer.zero_grad()
    loss.backward()
    policy.fusion_optimizer.step()
    after = list(policy.fusion.encoder.image_tower.parameters())
    assert any(not th.equal(a, b) for a, b in zip(before, after, strict=True))
    with pytest.raises(ValueError, match="box_features"):
        DiscreteSACPolicy(space, action_space, lambda _: 1e-3)  # the frozen-encoder fusion on crops


def test_config_refuses_the_prior_or_an_encoder_file_beside_a_trained_encoder() -> None:
    with pytest.raises(ConfigError, match="vlg-prior"):
        load_config("smoke", train_encoder=True)
    with pytest.raises(ConfigError, match="ignored"):
        load_config("smoke", method="vlg", train_encoder=True, encoder="weights.pt")


def test_a_run_trains_the_encoder_and_its_policy_file_acts_without_one(tmp_path: Path) -> None:
    config = load_config(
        "smoke", method="vlg", train_encoder=True, stage1_episodes=3, stage2_episodes=2, actor_process=True
    )
    run = train(config, tmp_path / "run", progress=False)
    fresh = build_model(config, make_training_env(config, PixelObservationEncoder()))
    trained = SACGraspAgent.load(run / "final_policy.pt")
    assert trained.metadata["encoder_sha256"] == IN_POLICY_ENCODER
    tower = trained.policy.fusion.encoder.image_tower
    assert any(
        not th.equal(a, b)
        for a, b in zip(tower.parameters(), fresh.policy.fusion.encoder.image_tower.parameters(), strict=True)
    ), "the encoder never trained"
    online = {k: v for k, v in trained.policy.fusion.state_dict().items() if "running_" in k}
    target = {k: v for k, v in trained.policy.fusion_target.state_dict().items() if "running_" in k}
    assert online and all(th.equal(online[k], target[k]) for k in online), "target batch-norm stats"
    import gymnasium as gym

    import vlgrasp_env  # noqa: F401

    env = gym.make("VLGraspClutter-v0")
    try:
        obs, _ = env.reset(seed=3)
        mask = env.unwrapped.action_masks()
        assert mask[trained.act(obs, mask)]
    finally:
        env.close()
    with pytest.raises(ValueError, match="reads crops"):
        SACGraspAgent(trained.policy, trained_encoder_stand_in())


def trained_encoder_stand_in():  # type: ignore[no-untyped-def]
    from vlgrasp_agents.encoders.embedded import EmbeddedEncoder

    return EmbeddedEncoder(text_backbone=fake_text)
