"""CLIPORT-Grasp: the top-down action grid, its network, its config and a run that acts where it trained."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from scipy.spatial.transform import Rotation

import vlgrasp_env  # noqa: F401  (registers the envs)
from vlgrasp_agents.cliport import CLIPortFusion, TopDownGraspGrid
from vlgrasp_agents.cliport.grid import GRASP_DEPTH, MIN_HEIGHT
from vlgrasp_agents.sac.agent import SACGraspAgent
from vlgrasp_agents.training import ConfigError, load_config, train
from vlgrasp_env.grasping.base import PointCloud
from vlgrasp_env.workspace import DEFAULT_WORKSPACE, Workspace


def test_every_index_is_one_cell_and_rotation_and_each_cell_centre_projects_into_its_own_pixel() -> None:
    grid = TopDownGraspGrid(cells=8, rotations=3)
    assert grid.max_grasps == 8 * 8 * 3
    seen = {grid.cell_of(i) for i in range(grid.max_grasps)}
    assert len(seen) == grid.max_grasps
    assert all(grid.index(*grid.cell_of(i)) == i for i in range(grid.max_grasps))
    table = np.column_stack([grid.cell_centres, np.zeros(64)])
    uv = np.rint(grid.camera.project(table)).astype(int)  # (col, row)
    rows, cols = np.divmod(np.arange(64), 8)
    np.testing.assert_array_equal(uv, np.column_stack([cols, rows]))
    # the image's top is the table's far side (x max), its columns run along -y
    assert (
        grid.cell_centres[0, 0] > grid.cell_centres[-1, 0]
        and grid.cell_centres[0, 1] > grid.cell_centres[7, 1]
    )
    with pytest.raises(ValueError, match="rotation 3"):
        grid.index(0, 0, 3)
    with pytest.raises(ValueError, match="cells"):
        TopDownGraspGrid(cells=0)


def test_grasps_point_down_close_along_their_rotation_and_sit_below_the_top_of_their_cell() -> None:
    grid = TopDownGraspGrid(cells=8, rotations=4)
    row, col = 2, 5
    x, y = grid.cell_centres[row * 8 + col]
    cloud = PointCloud(np.array([[x, y, 0.10], [x, y, 0.04]]))
    grasps = grid.propose(cloud, DEFAULT_WORKSPACE)
    assert len(grasps) == grid.max_grasps
    for r in range(4):
        i = grid.index(row, col, r)
        frame = Rotation.from_quat(grasps.quaternions[i]).as_matrix()
        np.testing.assert_allclose(frame[:, 2], [0.0, 0.0, -1.0], atol=1e-9)  # approach: straight down
        angle = np.pi * r / 4
        np.testing.assert_allclose(frame[:, 0], [np.cos(angle), np.sin(angle), 0.0], atol=1e-9)
        assert grasps.positions[i, 2] == pytest.approx(0.10 - GRASP_DEPTH)
    elsewhere = grid.index(6, 1, 0)
    assert grasps.positions[elsewhere, 2] == pytest.approx(MIN_HEIGHT)  # an empty cell: just above the table
    assert np.all(grasps.widths == grid.width) and grid.width > 0.05  # opened fully
    assert len(grid.propose(PointCloud(np.zeros((0, 3))), DEFAULT_WORKSPACE)) == 0
    with pytest.raises(ValueError, match="workspace"):
        grid.propose(cloud, Workspace(x=(0.3, 0.7)))


def test_a_grid_grasp_over_an_object_lifts_it_in_the_env() -> None:
    grid = TopDownGraspGrid()
    env = gym.make("VLGraspClutter-v0", proposer=grid, crop_source="image")
    try:
        obs, info = env.reset(seed=0, options={"max_grasps": 30})
        assert len(obs["grasps"]) == grid.max_grasps == info["num_candidates"]
        u = env.unwrapped
        lifted = []
        for body in list(u.scene.bodies)[:3]:
            cloud = u.point_cloud
            centre = cloud.points[cloud.object_ids == body].mean(axis=0)
            col, row = np.rint(grid.camera.project(centre[None]))[0].astype(int)
            for r in range(grid.rotations):
                _, _, terminated, truncated, info = env.step(grid.index(row, col, r))
                if info["grasped"] is not None or terminated or truncated:
                    break
            lifted.append(info["grasped"] is not None)
            if terminated or truncated:
                break
        assert any(lifted), "no grid grasp over an object's centre lifted anything"
    finally:
        env.close()


def test_the_network_gives_one_feature_per_action_conditioned_on_the_instruction() -> None:
    fusion = CLIPortFusion(feature_dim=6, cells=8, rotations=2, width=4, channels=4)
    image = th.randint(0, 256, (2, 1, 8, 8, 3), dtype=th.uint8)
    text = th.randn(2, 6)
    mask = th.ones(2, 128)
    mask[1, 100:] = 0
    out = fusion(image, text, th.zeros(2, 1, 3), th.ones(2, 1), th.zeros(2, 128, 1), mask)
    assert out.features.shape == (2, 128, 4) and out.attention is None
    assert not out.features[1, 100:].any() and out.features[1, :100].any()
    other = fusion(image, -text, th.zeros(2, 1, 3), th.ones(2, 1), th.zeros(2, 128, 1), mask)
    assert not th.allclose(out.features, other.features), "the instruction changes nothing"
    with pytest.raises(ValueError, match="8 x 8"):
        fusion(th.zeros(2, 1, 16, 16, 3, dtype=th.uint8), text, None, None, None, mask)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="TopDownGraspGrid"):
        fusion(image, text, None, None, None, th.ones(2, 48))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="multiple of 4"):
        CLIPortFusion(feature_dim=6, cells=10)


def test_the_method_needs_its_preset_flags_and_says_which() -> None:
    with pytest.raises(ConfigError, match=r"crop_source='boxes'.*--config cliport-grasp"):
        load_config("default", method="cliport-grasp")
    config = load_config("cliport-grasp")
    assert config.grid_actions == config.train_grasps == config.eval_grasps == 32 * 32 * 8


def test_a_run_trains_and_its_policy_acts_only_on_its_own_grid(tmp_path: Path) -> None:
    k = 8 * 8 * 2
    config = load_config(
        "cliport-grasp",
        action_cells=8,
        action_rotations=2,
        train_grasps=k,
        eval_grasps=k,
        stage1_episodes=2,
        stage2_episodes=1,
        buffer_size=64,
        batch_size=4,
        learning_starts=2,
        validation_every=0,
        checkpoint_every=3,
        actor_process=False,
    )
    run = train(config, tmp_path / "run", progress=False)
    agent = SACGraspAgent.load(run / "final_policy.pt")
    assert agent.acts_on_grid and agent.max_grasps == k
    options = agent.env_kwargs
    assert options["crop_source"] == "image" and options["proposer"] == TopDownGraspGrid(8, 2)
    env = gym.make("VLGraspClutter-v0", **options)
    try:
        obs, _ = env.reset(seed=5)
        mask = env.unwrapped.action_masks()
        assert mask[agent.act(obs, mask)]
    finally:
        env.close()
    other = gym.make("VLGraspClutter-v0", crop_source="image")  # the antipodal proposer's grasps
    try:
        obs, _ = other.reset(seed=5)
        with pytest.raises(ValueError, match="TopDownGraspGrid"):
            agent.act(obs, other.unwrapped.action_masks())
    finally:
        other.close()
