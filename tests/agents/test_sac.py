"""DiscreteSAC: masks, losses reaching the shared fusion, prior hook, SB3 round trips (synthetic task)."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from vlgrasp_agents.common.masks import masked_categorical, sample_valid_indices
from vlgrasp_agents.common.synthetic import SyntheticGroundingEnv
from vlgrasp_agents.sac import BoxSimilarityPrior, DiscreteSAC, EpisodeWindow
from vlgrasp_agents.sac.prior import evaluate_prior, kl_prior_policy
from vlgrasp_agents.sac.sac import DamagedModelFileError

TINY = {
    "fusion_kwargs": {"width": 16, "heads": 2, "grasp_hidden": 16, "position_hidden": 16},
    "net_arch": [16],
}


def small_env(**kwargs: object) -> SyntheticGroundingEnv:
    args: dict[str, object] = {
        "max_boxes": 4,
        "max_grasps": 10,
        "n_objects": (2, 4),
        "grasps_per_object": (1, 2),
        "stray_grasps": (0, 2),
        "feature_dim": 8,
    }
    args.update(kwargs)
    return SyntheticGroundingEnv(**args)  # type: ignore[arg-type]


def make_model(env: object = None, **kwargs: object) -> DiscreteSAC:
    params: dict[str, object] = {"learning_starts": 20, "batch_size": 8, "seed": 0, "device": "cpu"}
    params.update(kwargs)
    return DiscreteSAC("VLGPolicy", env or small_env(), policy_kwargs=TINY, **params)  # type: ignore[arg-type]


def obs_batch(env: SyntheticGroundingEnv, n: int) -> dict[str, np.ndarray]:
    rows = [env.reset(seed=i)[0] for i in range(n)]
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}


def test_masked_categorical_zero_on_padded_and_finite_on_empty_rows() -> None:
    logits = th.randn(3, 6) * 10
    mask = th.tensor([[1, 1, 0, 0, 1, 0], [0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]], dtype=th.bool)
    probs, log_probs = masked_categorical(logits, mask)
    assert th.all(probs[~mask] == 0) and th.all(log_probs[~mask] == 0)
    assert th.allclose(probs[0].sum(), th.ones(())) and th.allclose(probs[2, 0], th.ones(()))
    assert th.isfinite(log_probs).all() and th.all(probs[1] == 0)


def test_policy_gives_zero_probability_to_padded_grasps() -> None:
    env = small_env()
    model = make_model(env)
    obs, _ = model.policy.obs_to_tensor(obs_batch(env, 6))
    probs, _ = model.policy.action_distribution(obs)
    mask = obs["grasp_mask"] > 0  # type: ignore[index]
    assert th.all(probs[~mask] == 0)
    assert th.allclose(probs.sum(-1), th.ones(6))


def test_warmup_sampler_never_picks_padded_index() -> None:
    rng = np.random.default_rng(0)
    mask = rng.random((50, 30)) < 0.2
    mask[:, 7] = True
    for _ in range(20):
        picks = sample_valid_indices(mask, rng)
        assert mask[np.arange(50), picks].all()
    # through the algorithm: the env raises on any padded index, so a warm-up-only run proves it
    model = make_model(learning_starts=10_000)
    model.learn(300)
    assert model.num_timesteps == 300


def test_predict_honours_observation_mask_and_action_masks() -> None:
    env = small_env()
    model = make_model(env)
    obs, _ = env.reset(seed=3)
    valid = np.flatnonzero(obs["grasp_mask"])
    picks = {int(model.predict(obs, deterministic=False)[0]) for _ in range(200)}
    assert picks <= set(valid.tolist()) and len(picks) > 1
    only = np.zeros_like(obs["grasp_mask"])
    only[valid[-1]] = 1
    for det in (True, False):
        assert int(model.predict(obs, deterministic=det, action_masks=only)[0]) == valid[-1]


def _fusion_grad_norm(model: DiscreteSAC) -> float:
    return sum(float(p.grad.abs().sum()) for p in model.policy.fusion.parameters() if p.grad is not None)


def test_both_losses_reach_fusion_and_only_their_own_heads() -> None:
    model = make_model()
    model.learn(40)
    assert model.replay_buffer is not None
    data = model.replay_buffer.sample(8)
    for name in ("critic", "actor"):
        model.policy.zero_grad(set_to_none=True)
        losses = model.compute_losses(data, th.tensor(0.2))
        getattr(losses, name).backward()
        assert _fusion_grad_norm(model) > 0, f"{name} loss does not reach the fusion"
        other = model.policy.actor if name == "critic" else model.policy.critic
        assert all(p.grad is None or float(p.grad.abs().sum()) == 0 for p in other.parameters())
    assert all(p.grad is None for p in model.policy.fusion_target.parameters())


def test_train_updates_fusion_and_polyak_moves_target() -> None:
    model = make_model(tau=0.5)
    model.learn(40)
    before = [p.detach().clone() for p in model.policy.fusion.parameters()]
    target_before = [p.detach().clone() for p in model.policy.fusion_target.parameters()]
    model.train(gradient_steps=1, batch_size=8)
    after = list(model.policy.fusion.parameters())
    assert any(not th.equal(a, b) for a, b in zip(after, before, strict=True))
    for t_old, t_new, online in zip(
        target_before, model.policy.fusion_target.parameters(), after, strict=True
    ):
        assert th.allclose(t_new, 0.5 * t_old + 0.5 * online.detach(), atol=1e-6)


def test_per_state_target_entropy_follows_valid_count() -> None:
    model = make_model(target_entropy_ratio=0.5)
    model.learn(40)
    assert model.replay_buffer is not None
    data = model.replay_buffer.sample(8)
    losses = model.compute_losses(data, th.tensor(0.2))
    n_valid = data.observations["grasp_mask"].float().sum(-1)  # type: ignore[index]
    assert th.allclose(losses.target_entropy, 0.5 * th.log(n_valid))
    assert th.all(losses.entropy <= th.log(n_valid) + 1e-5)


def test_prior_kl_is_zero_at_prior_and_weighted_into_training() -> None:
    mask = th.tensor([[1, 1, 1, 0]], dtype=th.bool)
    prior = evaluate_prior("p", {"p": th.tensor([[2.0, 1.0, 1.0, 5.0]])}, mask)
    assert th.allclose(prior, th.tensor([[0.5, 0.25, 0.25, 0.0]]))
    assert abs(float(kl_prior_policy(prior, th.log(prior.clamp_min(1e-30)) * mask))) < 1e-6
    assert float(kl_prior_policy(prior, th.log(th.tensor([[0.1, 0.1, 0.8, 0.0]]).clamp_min(1e-30)))) > 0.1

    schedule = EpisodeWindow(weight=2.0, episodes=3)
    assert schedule(0, 2) == 2.0 and schedule(0, 3) == 0.0
    model = make_model(prior=BoxSimilarityPrior(scale=10.0), prior_weight=schedule)
    model.learn(60)
    assert model.current_prior_weight() == 0.0  # more than 3 episodes in 60 steps
    assert model.replay_buffer is not None
    losses = model.compute_losses(model.replay_buffer.sample(8), th.tensor(0.2), prior_weight=1.0)
    assert losses.prior_kl is not None and float(losses.prior_kl.detach()) >= 0


def test_save_load_round_trip_gives_identical_actions(tmp_path: Path) -> None:
    env = small_env()
    model = make_model(env, ent_coef="auto_0.3")
    model.learn(60)
    path = tmp_path / "sac.zip"
    model.save(path)
    loaded = DiscreteSAC.load(path, env=env, device="cpu")
    batch = obs_batch(env, 16)
    a0, _ = model.predict(batch, deterministic=True)
    a1, _ = loaded.predict(batch, deterministic=True)
    assert np.array_equal(a0, a1)
    t0, _ = model.policy.obs_to_tensor(batch)
    with th.no_grad():
        assert th.allclose(model.policy.action_distribution(t0)[0], loaded.policy.action_distribution(t0)[0])
    assert loaded.log_ent_coef is not None and model.log_ent_coef is not None
    assert th.allclose(loaded.log_ent_coef, model.log_ent_coef)
    loaded.learn(10, reset_num_timesteps=False)  # optimizers restored and usable


@pytest.mark.parametrize("n_envs", [1, 2])
def test_tiny_learn_with_callback_progress_bar_and_tensorboard(n_envs: int, tmp_path: Path) -> None:
    class Count(BaseCallback):
        calls = 0

        def _on_step(self) -> bool:
            Count.calls += 1
            return True

    env = DummyVecEnv([small_env for _ in range(n_envs)])
    model = make_model(env, tensorboard_log=str(tmp_path), learning_starts=16)
    model.learn(80, callback=Count(), progress_bar=True)
    assert model.num_timesteps >= 80 and Count.calls == model.num_timesteps // n_envs
    assert model._n_updates > 0
    assert list(tmp_path.rglob("events.out.tfevents*")), "no tensorboard event file"
    actions, _ = model.predict(env.reset(), deterministic=True)
    assert actions.shape == (n_envs,)


def test_bad_observation_space_is_refused_with_the_key_name() -> None:
    env = small_env()
    env.observation_space = spaces.Dict({k: v for k, v in env.observation_space.items() if k != "grasp_mask"})
    with pytest.raises(ValueError, match="grasp_mask"):
        make_model(env)
    with pytest.raises(ValueError, match="target_entropy_ratio"):
        make_model(target_entropy_ratio=2.0)


@pytest.fixture(scope="module")
def saved_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One good archive for the damage tests (copied by each test, never changed)."""
    path = tmp_path_factory.mktemp("good") / "sac.zip"
    make_model().save(path)
    return path


@pytest.mark.parametrize("interrupt", [RuntimeError("killed mid-save"), KeyboardInterrupt()])
def test_interrupted_save_keeps_the_previous_file_and_leaves_no_temp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, interrupt: BaseException
) -> None:
    from stable_baselines3.common import save_util

    env = small_env()
    model = make_model(env)
    path = tmp_path / "sac.zip"
    model.save(path)
    before = path.read_bytes()
    real_save = save_util.th.save
    calls: list[object] = []

    def save_then_die(obj: object, file: Any, *args: Any, **kwargs: Any) -> None:
        calls.append(obj)
        if len(calls) == 2:  # the first member is written, the second is cut short
            file.write(b"half a tensor")
            raise interrupt
        real_save(obj, file, *args, **kwargs)

    model.learn(30)  # the new save would hold different weights
    monkeypatch.setattr(save_util.th, "save", save_then_die)
    with pytest.raises(type(interrupt)):
        model.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sac.zip"]
    DiscreteSAC.load(path, env=env, device="cpu")


def test_save_keeps_sb3_naming(tmp_path: Path) -> None:
    model = make_model()
    model.save(tmp_path / "plain")
    model.save(tmp_path / "named.v1")
    model.save(str(tmp_path / "as_text"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["as_text.zip", "named.v1", "plain.zip"]
    assert DiscreteSAC.load(tmp_path / "plain", device="cpu").observation_space == model.observation_space
    DiscreteSAC.load(tmp_path / "named.v1", device="cpu")
    buffer = io.BytesIO()  # an open file is still written directly
    model.save(buffer)
    assert zipfile.is_zipfile(io.BytesIO(buffer.getvalue()))


def test_interrupted_replay_buffer_save_keeps_the_previous_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from stable_baselines3.common import save_util

    model = make_model()
    model.learn(25)
    model.save_replay_buffer(tmp_path / "buffer")
    path = tmp_path / "buffer.pkl"
    before = path.read_bytes()

    def dump_then_die(obj: object, file: Any, *args: Any, **kwargs: Any) -> None:
        file.write(before[:100])
        raise RuntimeError("killed mid-save")

    model.learn(10, reset_num_timesteps=False)
    monkeypatch.setattr(save_util.pickle, "dump", dump_then_die)
    with pytest.raises(RuntimeError, match="killed"):
        model.save_replay_buffer(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["buffer.pkl"]
    model.load_replay_buffer(path)
    assert model.replay_buffer is not None and model.replay_buffer.size() > 0


def _truncated(good: bytes) -> bytes:
    return good[: len(good) // 2]


def _flipped(good: bytes) -> bytes:
    start = good.index(b"policy.pth") + 200  # inside the stored policy weights
    return good[:start] + bytes([good[start] ^ 0xFF]) + good[start + 1 :]


@pytest.mark.parametrize(
    ("make_bytes", "detail"),
    [
        (_truncated, ""),  # may end inside a stored member, which is a zip itself
        (lambda good: np.random.default_rng(0).bytes(4096), "not a zip archive"),
        (lambda good: b"", "empty"),
        (lambda good: b"this is not a model\n" * 20, "holds text"),
        (_flipped, "CRC"),
    ],
    ids=["truncated", "random", "empty", "text", "flipped-byte"],
)
def test_damaged_model_file_is_named_and_called_damaged(
    tmp_path: Path, saved_model: Path, make_bytes: Any, detail: str
) -> None:
    path = tmp_path / "broken_sac.zip"
    path.write_bytes(make_bytes(saved_model.read_bytes()))
    with pytest.raises(
        DamagedModelFileError, match=rf"broken_sac\.zip: the saved model file is damaged.*{detail}"
    ):
        DiscreteSAC.load(path, device="cpu")
    with pytest.raises(ValueError, match="damaged"):  # also a ValueError, and found without the suffix
        DiscreteSAC.load(tmp_path / "broken_sac", device="cpu")


def test_zip_without_model_members_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "other.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(DamagedModelFileError, match=r"other\.zip: .* lacks data, policy\.pth"):
        DiscreteSAC.load(path, device="cpu")
    with pytest.raises(FileNotFoundError):  # a missing file is still SB3's error
        DiscreteSAC.load(tmp_path / "missing.zip", device="cpu")


def test_a_custom_fusion_class_plugs_in_without_a_new_algorithm() -> None:
    from vlgrasp_agents.fusion import VLGFusion

    class FiLMOnly(VLGFusion):
        def __init__(self, feature_dim: int, **kwargs: object) -> None:
            super().__init__(feature_dim, mode="film", **kwargs)  # type: ignore[arg-type]

    kwargs = {**TINY, "fusion_class": FiLMOnly}
    model = DiscreteSAC(
        "VLGPolicy", small_env(), policy_kwargs=kwargs, learning_starts=5, batch_size=4, seed=0
    )
    assert isinstance(model.policy.fusion, FiLMOnly) and model.policy.fusion.mode == "film"
    model.learn(12)
    assert model.policy._get_constructor_parameters()["fusion_class"] is FiLMOnly


def test_a_zip_of_another_task_is_refused_when_loaded_not_when_acting(
    saved_model: Path, tmp_path: Path
) -> None:
    from vlgrasp_agents.sac.agent import AgentFileError, SACGraspAgent

    with pytest.raises(
        AgentFileError, match=r"sac\.zip was trained on 8-dimensional features, but the encoder"
    ):
        SACGraspAgent.load(saved_model)  # 8-d synthetic features against the default encoder's
    bare = tmp_path / "other.zip"
    with zipfile.ZipFile(bare, "w") as archive:
        archive.writestr("data", "{}")
        archive.writestr("policy.pth", b"")
        archive.writestr("pytorch_variables.pth", b"")
    with pytest.raises(
        AgentFileError, match=r"other\.zip is an SB3 \.zip that does not load as a DiscreteSAC"
    ):
        SACGraspAgent.load(bare)
