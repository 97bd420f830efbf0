"""A trained discrete-SAC grasp policy acting on the native observation (the ``NativePolicy`` protocol).

Training works on the padded, encoded layout; evaluation, baselines and the demo drive policies on the
native one. :class:`SACGraspAgent` joins the two: it pads an observation with the same layout the policy
was trained on, encodes it with the frozen encoder, and asks the per-grasp actor for logits. The fusion and
heads are applied per grasp, so the number of grasps at evaluation (``max_grasps``) may differ from the one
used in training states; the padded layout is rebuilt here rather than through SB3's ``predict``, whose
shape check would pin it.

Files: :meth:`SACGraspAgent.save` writes a policy-only file (weights, the constructor arguments, the
encoder's name and padding sizes), a few MB; :meth:`SACGraspAgent.load` reads it or a full
:class:`~vlgrasp_agents.sac.DiscreteSAC` ``.zip`` saved by ``model.save``.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from numpy.typing import NDArray

from vlgrasp_agents.common.masks import masked_argmax, masked_categorical
from vlgrasp_agents.common.torch_files import load_torch_file
from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.observation import ObservationTransform, as_transform
from vlgrasp_agents.sac.policies import DiscreteSACPolicy
from vlgrasp_env.atomic import atomic_path
from vlgrasp_env.grasping.base import unlike_failed
from vlgrasp_env.wrappers import pad_observation

POLICY_FORMAT = "vlgrasp-sac-policy/1"
#: Named ways for a trained agent to act: ``deterministic`` and ``avoid_failed`` of :class:`SACGraspAgent`.
ACTING_MODES: dict[str, dict[str, bool]] = {
    "greedy": {"deterministic": True, "avoid_failed": False},
    "greedy-avoid": {"deterministic": True, "avoid_failed": True},
    "sample": {"deterministic": False, "avoid_failed": False},
    "sample-avoid": {"deterministic": False, "avoid_failed": True},
}


def acting_mode_of(deterministic: bool, avoid_failed: bool) -> str:
    """The :data:`ACTING_MODES` name of a pair of flags."""
    return next(
        name
        for name, flags in ACTING_MODES.items()
        if flags == {"deterministic": bool(deterministic), "avoid_failed": bool(avoid_failed)}
    )


class AgentFileError(ValueError):
    """A policy file is missing, damaged or of another format; the message names the file."""


def sha256_of(path: str | os.PathLike[str]) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def policy_to_tensors(obs: dict[str, Any], device: th.device | str = "cpu") -> dict[str, th.Tensor]:
    """One encoded observation as a batch of one (B = 1) tensor dict."""
    return {k: th.as_tensor(np.asarray(v)).unsqueeze(0).to(device) for k, v in obs.items()}


def _recorded_encoder(
    file: Path, metadata: dict[str, Any], weights_given: str | os.PathLike[str] | None = None
) -> VisionLanguageEncoder | None:
    """The encoder a policy file was trained with: ``weights_given`` (checked against the SHA-256 the file
    records), else the weights its config names, else the shipped one; None for a policy whose encoder
    trained inside it (it needs none)."""
    from vlgrasp_agents.encoders.in_policy import IN_POLICY_ENCODER

    expected = metadata.get("encoder_sha256")
    if expected == IN_POLICY_ENCODER:
        return None
    path = str(weights_given or metadata.get("config", {}).get("encoder") or "")
    if not path:
        from vlgrasp_agents.encoders import load_default_encoder
        from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS_SHA256

        if expected and expected != DEFAULT_WEIGHTS_SHA256:
            # features of other weights would feed the policy without a word: refuse instead
            raise AgentFileError(
                f"{file} was trained beside the encoder with SHA-256 {expected}, but this package's default "
                f"encoder is {DEFAULT_WEIGHTS_SHA256}; pass those weights (encoder_weights=FILE, --encoder "
                "FILE) or retrain the policy"
            )
        return load_default_encoder()
    from vlgrasp_agents.encoders.embedded import EmbeddedEncoder
    from vlgrasp_agents.encoders.text_tower import sha256_of as weights_sha256

    weights = Path(path)
    if not weights.is_file():
        if weights_given:
            raise AgentFileError(f"no encoder weights at {weights} (given for {file})")
        raise AgentFileError(
            f"{file} was trained with the encoder {weights}, which is missing; pass encoder= or restore it"
        )
    if expected and weights_sha256(weights) != expected:
        what = "these weights" if weights_given else f"another {weights}"
        raise AgentFileError(
            f"{file} was trained beside the encoder with SHA-256 {expected}, not {what} "
            f"({weights_sha256(weights)}); pass the weights it was trained with or retrain it"
        )
    return EmbeddedEncoder.load(weights)


def _transform_for(
    policy: DiscreteSACPolicy, encoder: VisionLanguageEncoder | ObservationTransform | None
) -> ObservationTransform:
    """What turns padded observations into the policy's input: crops for a policy that reads pixels,
    encoder features otherwise."""
    from vlgrasp_agents.encoders.in_policy import PixelObservationEncoder, holds_grasp_poses

    if policy.reads_pixels:
        if isinstance(encoder, PixelObservationEncoder):
            return encoder
        if isinstance(encoder, VisionLanguageEncoder):
            raise ValueError(
                "this policy trained its own encoder and reads crops; pass encoder=None, not a "
                f"{type(encoder).__name__}"
            )
        size = int(policy.observation_space["box_crops"].shape[1])  # type: ignore[index]
        return PixelObservationEncoder(
            image_size=size, grasp_poses=holds_grasp_poses(policy.observation_space)
        )
    if encoder is None:
        raise ValueError("this policy reads the features of a frozen encoder; pass the one it trained with")
    return as_transform(encoder)


def _is_sb3_zip(path: Path) -> bool:
    """SB3's ``model.save`` archives hold a top-level ``data`` member; torch.save archives do not."""
    if not zipfile.is_zipfile(path):
        return False
    try:
        with zipfile.ZipFile(path) as archive:
            return "data" in archive.namelist()
    except zipfile.BadZipFile:
        return False


#: The fields every policy file holds, and the types they must have.
POLICY_FIELDS: dict[str, type | tuple[type, ...]] = {
    "policy": dict,
    "state_dict": dict,
    "max_boxes": int,
    "max_grasps": int,
}


def read_policy_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A policy file's payload, verified (CRCs, allow-listed unpickling, format and fields); every failure
    is an :class:`AgentFileError` that names the file."""
    file = Path(path)
    payload = load_torch_file(file, AgentFileError, "policy file")
    if not isinstance(payload, dict) or payload.get("format") != POLICY_FORMAT:
        raise AgentFileError(f"{file} is not a {POLICY_FORMAT} file")
    for name, kind in POLICY_FIELDS.items():
        if name not in payload:
            raise AgentFileError(f"{file} is a {POLICY_FORMAT} file without the field {name!r}: damaged")
        if not isinstance(payload[name], kind) or isinstance(payload[name], bool):
            raise AgentFileError(
                f"{file}: field {name!r} is a {type(payload[name]).__name__}, not a "
                f"{getattr(kind, '__name__', kind)}"
            )
    if not isinstance(payload.get("metadata", {}), dict):
        raise AgentFileError(f"{file}: field 'metadata' is not a dict")
    return payload


class SACGraspAgent:
    """Greedy (or sampling) grasp choice of a trained :class:`DiscreteSACPolicy` on native observations.

    :param policy: the trained policy (its fusion, actor and critics).
    :param encoder: the frozen encoder the policy was trained with (or the observation transform of its
        training env); None for a policy whose encoder trained inside it, which reads crops.
    :param max_boxes: N of the padded layout (20 in training).
    :param max_grasps: K at evaluation; every proposed grasp is a query when it is the proposer's maximum.
    :param deterministic: argmax of the logits (evaluation) instead of sampling.
    :param avoid_failed: pass over grasps like one that already lifted nothing in this episode (within
        1.5 cm and 20 degrees; :func:`vlgrasp_env.grasping.base.unlike_failed`). A failed grasp leaves the
        scene as it was, so a greedy policy would choose the same grasp again; the attempt is known to have
        failed when the next observation has as many boxes as the one it was chosen in.
    """

    def __init__(
        self,
        policy: DiscreteSACPolicy,
        encoder: VisionLanguageEncoder | ObservationTransform | None,
        max_boxes: int = 20,
        max_grasps: int = 100,
        crop_size: int = 64,
        deterministic: bool = True,
        seed: int = 0,
        metadata: dict[str, Any] | None = None,
        avoid_failed: bool = False,
    ) -> None:
        if max_boxes < 1 or max_grasps < 1:
            raise ValueError(f"max_boxes and max_grasps must be >= 1, got {max_boxes}, {max_grasps}")
        self.policy = policy
        self.policy.set_training_mode(False)
        self.encoder = _transform_for(policy, encoder)
        self.max_boxes = int(max_boxes)
        self.max_grasps = int(max_grasps)
        self.crop_shape = (int(crop_size), int(crop_size), 3)
        self.deterministic = deterministic
        self.avoid_failed = avoid_failed
        self._failed: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        self._last: tuple[int, NDArray[np.float64], NDArray[np.float64]] | None = None
        self._seed = seed
        self._generator = th.Generator().manual_seed(seed)
        self.metadata = dict(metadata or {})
        self.last_attention: NDArray[np.float32] | None = None
        self.last_probs: NDArray[np.float32] | None = None

    @property
    def acting_mode(self) -> str:
        """How it acts, as an :data:`ACTING_MODES` name (evaluation reports record it)."""
        return acting_mode_of(self.deterministic, self.avoid_failed)

    # -- NativePolicy ---------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self._generator = th.Generator().manual_seed(self._seed if seed is None else int(seed))
        self._failed, self._last = [], None

    def _fresh(self, observation: dict[str, Any], mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``mask`` without grasps like one that already failed (unchanged if that leaves nothing)."""
        grasps = np.asarray(observation["grasps"], dtype=np.float64).reshape(-1, 7)
        n_boxes = len(observation["crops"])
        if self._last is not None and n_boxes >= self._last[0]:
            self._failed.append((self._last[1], self._last[2]))
        if not self._failed:
            return mask
        fresh = np.zeros_like(mask)
        k = min(len(grasps), mask.shape[0])
        fresh[:k] = unlike_failed(grasps[:k, :3], grasps[:k, 3:], self._failed)
        return mask & fresh if (mask & fresh).any() else mask

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Env options the policy was trained in and must act in (crop source; the action grid of
        CLIPORT-Grasp as the proposer); ``vlgrasp evaluate`` builds its env with them."""
        config = self.metadata.get("config")
        if not isinstance(config, dict):
            return {}
        from vlgrasp_agents.training.config import env_options

        return env_options(config)

    @property
    def acts_on_grid(self) -> bool:
        """Whether the action index is a cell x rotation of a fixed grid (the policy stores no poses)."""
        from vlgrasp_agents.encoders.in_policy import holds_grasp_poses

        return self.policy.reads_pixels and not holds_grasp_poses(self.policy.observation_space)

    def encode(self, observation: dict[str, Any]) -> dict[str, Any]:
        """The padded, encoded form of a native observation (what the policy reads)."""
        if self.acts_on_grid and len(observation["grasps"]) != self.max_grasps:
            raise ValueError(
                f"this policy acts on the {self.max_grasps} grasps of a TopDownGraspGrid, the observation "
                f"has {len(observation['grasps'])}: build the env with the policy's env_kwargs "
                f"({sorted(self.env_kwargs)})"
            )
        padded = pad_observation(observation, self.max_boxes, self.max_grasps, self.crop_shape)
        return self.encoder.encode_batch([padded])[0]

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        encoded = self.encode(observation)
        batch = policy_to_tensors(encoded, self.policy.device)
        limit = np.zeros(self.max_grasps, dtype=bool)
        mask = np.asarray(action_mask, dtype=bool)[: self.max_grasps]
        if self.avoid_failed:
            mask = self._fresh(observation, mask)
        limit[: mask.shape[0]] = mask
        batch["grasp_mask"] = batch["grasp_mask"] * th.as_tensor(limit, dtype=batch["grasp_mask"].dtype)
        with th.no_grad():
            out = self.policy.fuse(batch, need_weights=True)
            logits = self.policy.actor(out.features)
            valid = self.policy.grasp_mask(batch)
            probs, _ = masked_categorical(logits, valid)
            if self.deterministic:
                index = masked_argmax(logits, valid)
            else:
                index = th.multinomial(probs, 1, generator=self._generator).squeeze(-1)
        self.last_probs = probs[0].cpu().numpy()
        self.last_attention = None if out.attention is None else out.attention[0].cpu().numpy()
        choice = int(index[0])
        if choice >= mask.shape[0] or not mask[choice]:
            raise RuntimeError(f"the policy chose grasp {choice}, which the action mask excludes")
        if self.avoid_failed:
            grasp = np.asarray(observation["grasps"], dtype=np.float64).reshape(-1, 7)[choice]
            self._last = (len(observation["crops"]), grasp[:3].copy(), grasp[3:].copy())
        return choice

    # -- files ----------------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str], **metadata: Any) -> Path:
        """Write the policy-only file atomically (weights + what is needed to rebuild and pad)."""
        payload = {
            "format": POLICY_FORMAT,
            "policy": self.policy._get_constructor_parameters(),
            "state_dict": self.policy.state_dict(),
            "max_boxes": self.max_boxes,
            "max_grasps": self.max_grasps,
            "crop_size": self.crop_shape[0],
            "metadata": {**self.metadata, **metadata},
        }
        with atomic_path(path, suffix=".pt") as temp:
            th.save(payload, temp)
        return Path(path)

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        encoder: VisionLanguageEncoder | None = None,
        sha256: str | None = None,
        max_grasps: int | None = None,
        deterministic: bool | None = None,
        seed: int = 0,
        avoid_failed: bool | None = None,
        encoder_weights: str | os.PathLike[str] | None = None,
    ) -> SACGraspAgent:
        """Load a policy file (``.pt`` from :meth:`save`) or a ``DiscreteSAC`` ``.zip``.

        ``sha256``, when given, must match the file (the shipped agent's model card publishes it). When
        ``encoder`` is None, the encoder is the one the file records: ``encoder_weights`` (embedded-encoder
        weights, refused unless they are the bytes the policy trained beside), else the weights its config
        names, else the shipped default. ``deterministic`` and ``avoid_failed`` None take the mode the file's
        metadata records (``acting_mode``; for ``avoid_failed`` also its older ``avoid_failed`` field), else
        greedy without avoiding failed grasps.
        """
        if encoder is not None and encoder_weights is not None:
            raise ValueError("pass encoder= or encoder_weights=, not both")
        file = Path(path)
        if not file.is_file():
            raise AgentFileError(
                f"no policy file at {file} (a .pt from SACGraspAgent.save or a DiscreteSAC .zip)"
            )
        if sha256 is not None:
            actual = sha256_of(file)
            if actual != sha256:
                raise AgentFileError(
                    f"{file} has SHA-256 {actual}, expected {sha256}: the file is damaged or was replaced; "
                    "reinstall the package or retrain it"
                )
        if _is_sb3_zip(file):
            if encoder is None and encoder_weights is not None:
                from vlgrasp_agents.encoders.embedded import EmbeddedEncoder

                encoder = EmbeddedEncoder.load(Path(encoder_weights))
            agent = cls._from_sb3_zip(file, encoder, max_grasps, deterministic is not False, seed)
            agent.avoid_failed = bool(avoid_failed)
            return agent
        payload = read_policy_file(file)
        metadata = dict(payload.get("metadata", {}))
        mode = metadata.get("acting_mode")
        if mode is not None and mode not in ACTING_MODES:
            raise AgentFileError(
                f"{file}: metadata 'acting_mode' {mode!r} is not one of {', '.join(ACTING_MODES)}"
            )
        recorded = ACTING_MODES[mode] if mode is not None else {}
        if deterministic is None:
            deterministic = recorded.get("deterministic", True)
        if avoid_failed is None:
            avoid_failed = bool(recorded.get("avoid_failed", metadata.get("avoid_failed", False)))
        if encoder is None:
            encoder = _recorded_encoder(file, metadata, encoder_weights)
        kwargs = dict(payload["policy"])
        kwargs.pop("normalize_images", None)  # written by files saved before the policy dropped it
        try:
            policy = DiscreteSACPolicy(**kwargs)
        except (TypeError, ValueError, KeyError, AttributeError) as error:
            raise AgentFileError(f"{file}: field 'policy' does not describe a policy ({error})") from error
        try:
            policy.load_state_dict(payload["state_dict"])
        except RuntimeError as error:
            raise AgentFileError(f"{file}: weights do not fit the stored architecture: {error}") from error
        if not all(bool(th.isfinite(p).all()) for p in policy.state_dict().values() if p.is_floating_point()):
            raise AgentFileError(f"{file} holds non-finite weights; it is damaged")
        return cls(
            policy,
            encoder,
            max_boxes=int(payload["max_boxes"]),
            max_grasps=int(max_grasps or payload["max_grasps"]),
            crop_size=int(payload.get("crop_size", 64)),
            deterministic=deterministic,
            seed=seed,
            metadata=metadata,
            avoid_failed=avoid_failed,
        )

    @classmethod
    def _from_sb3_zip(
        cls,
        file: Path,
        encoder: VisionLanguageEncoder | None,
        max_grasps: int | None,
        deterministic: bool,
        seed: int,
    ) -> SACGraspAgent:
        from gymnasium import spaces

        from vlgrasp_agents.sac.sac import DiscreteSAC

        try:  # DiscreteSAC.load checks the archive's CRCs first (check_model_archive)
            model = DiscreteSAC.load(file, device="cpu")
        except Exception as error:  # SB3 raises many types for zips of other algorithms and versions
            raise AgentFileError(
                f"{file} is an SB3 .zip that does not load as a DiscreteSAC ({type(error).__name__}: "
                f"{str(error)[:200]})"
            ) from error
        obs_space, action_space = model.observation_space, model.action_space
        needed = ("box_mask", "grasps", "grasp_mask")
        if not isinstance(obs_space, spaces.Dict) or any(key not in obs_space.spaces for key in needed):
            raise AgentFileError(
                f"{file} is a DiscreteSAC trained on another task: its observation space {obs_space} lacks "
                f"the padded grasping layout ({', '.join(needed)}; vlgrasp_env.wrappers.PadObservation)"
            )
        k = int(obs_space["grasps"].shape[0])  # type: ignore[index]
        if not isinstance(action_space, spaces.Discrete) or int(action_space.n) != k:
            raise AgentFileError(
                f"{file} is a DiscreteSAC trained on another task: its action space {action_space} is not "
                f"one action per grasp (Discrete({k}))"
            )
        if encoder is None and not model.policy.reads_pixels:
            from vlgrasp_agents.encoders import load_default_encoder

            encoder = load_default_encoder()
        features = obs_space.spaces.get("text_feature")
        dim = getattr(encoder, "dim", None)
        if features is not None and features.shape and dim is not None and features.shape[-1] != dim:
            raise AgentFileError(
                f"{file} was trained on {features.shape[-1]}-dimensional features, but the encoder gives "
                f"{dim}: it comes from another task or encoder; pass the encoder it was trained with"
            )
        n_max = int(model.observation_space["box_mask"].shape[0])  # type: ignore[index]
        k_max = int(model.observation_space["grasps"].shape[0])  # type: ignore[index]
        return cls(
            model.policy,
            encoder,
            max_boxes=n_max,
            max_grasps=int(max_grasps or k_max),
            deterministic=deterministic,
            seed=seed,
        )
