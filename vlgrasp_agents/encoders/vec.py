"""`EncodeObservation` for SB3 vector envs: one image batch for the crops of every sub-env per step.

Wrapping each sub-env in :class:`~vlgrasp_agents.encoders.observation.EncodeObservation` also works (and is
what a SubprocVecEnv needs, each process with its own encoder copy); this wrapper is for the in-process
DummyVecEnv, where batching across envs saves a forward pass per env.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.observation import ObservationEncoder, encoded_space


class VecEncodeObservation(VecEnvWrapper):
    """Encodes a VecEnv's padded Dict observations (also each ``terminal_observation`` in the infos)."""

    def __init__(self, venv: VecEnv, encoder: VisionLanguageEncoder, cache_size: int = 4096) -> None:
        self.encoder = ObservationEncoder(encoder, cache_size=cache_size)
        super().__init__(venv, observation_space=encoded_space(venv.observation_space, self.encoder.dim))

    def _encode(self, observations: VecEnvObs) -> dict[str, np.ndarray]:
        if not isinstance(observations, dict):
            raise ValueError("VecEncodeObservation needs Dict observations (the FixedSizeObservation layout)")
        n = self.venv.num_envs
        per_env = [{key: value[i] for key, value in observations.items()} for i in range(n)]
        encoded = self.encoder.encode_batch(per_env)
        return {key: np.stack([item[key] for item in encoded]) for key in encoded[0]}

    def reset(self) -> VecEnvObs:
        return self._encode(self.venv.reset())

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, dones, infos = self.venv.step_wait()
        terminal = [i for i, info in enumerate(infos) if info.get("terminal_observation") is not None]
        if terminal:
            encoded = self.encoder.encode_batch([infos[i]["terminal_observation"] for i in terminal])
            for i, item in zip(terminal, encoded, strict=True):
                infos[i]["terminal_observation"] = item
        return self._encode(observations), rewards, dones, infos
