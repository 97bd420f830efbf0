"""Soak (slow): 300 random-policy episodes over both stages; no exception, no NaN, bounded memory growth."""

from __future__ import annotations

import resource
import sys

import numpy as np
import pytest

from vlgrasp_env.env import VLGraspClutterEnv

EPISODES = 300
MAX_RSS_GROWTH_MB = 50.0


def rss_mb() -> float:
    """Current resident set size (Linux /proc), else the peak from getrusage."""
    try:
        with open("/proc/self/statm") as handle:
            pages = int(handle.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except OSError:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / (2**20 if sys.platform == "darwin" else 2**10)


def assert_finite(obs: dict) -> None:
    for key in ("box_positions", "grasps"):
        assert np.all(np.isfinite(obs[key])), f"NaN or inf in {key}"
    assert obs["crops"].dtype == np.uint8 and obs["box_grasp_map"].dtype == np.int8


@pytest.mark.slow
def test_soak_random_episodes() -> None:
    env = VLGraspClutterEnv()
    rng = np.random.default_rng(0)
    # warm-up episodes first: caches (URDF files, meshes, imports) are not leaks
    for seed in range(5):
        env.reset(seed=10_000 + seed, options={"stage": 1 + seed % 2})
    base = rss_mb()
    steps = 0
    for episode in range(EPISODES):
        stage = 1 + episode % 2
        obs, _ = env.reset(seed=episode, options={"stage": stage})
        assert_finite(obs)
        done = False
        limit = 5 if stage == 1 else 8
        for _ in range(limit):
            if not len(obs["grasps"]):
                break
            obs, reward, term, trunc, _ = env.step(int(rng.integers(len(obs["grasps"]))))
            steps += 1
            assert np.isfinite(reward)
            assert_finite(obs)
            done = term or trunc
            if done:
                break
        assert done or not len(obs["grasps"]), f"episode {episode} did not end within {limit} grasps"
    growth = rss_mb() - base
    env.close()
    assert growth < MAX_RSS_GROWTH_MB, f"resident memory grew {growth:.1f} MB over {EPISODES} episodes"
    assert steps > EPISODES
