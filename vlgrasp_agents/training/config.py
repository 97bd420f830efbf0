"""The training configuration: one typed dataclass, named presets, files, and CLI flags made from it.

Every field of :class:`TrainConfig` is a ``vlgrasp train`` flag (``stage1_episodes`` is
``--stage1-episodes``), so the parser can never drift from the config. Precedence: the preset or file
given by ``--config``, then the flags given on the command line. The resolved config is saved as
``config.json`` in the run folder.

Presets:
- ``default``: what this project measured to train well on 2 CPU cores inside the time bar (see the model
  card of the shipped agent for each difference from ``paper`` and its measured effect), with the
  CLIP-guided loss (``vlg-prior``: the paper's "Ours w/ CLIP-guided loss"), which did better than ``vlg``
  on random scenes that neither training nor the test arrangements use;
- ``paper``: the paper's ``vlg`` method with its schedule and network (stage I 500 episodes, stage II
  1,500; width 512, 8 heads, 1 layer; Adam 3e-4, gamma 0.99, alpha from 0.2) with the reference code's
  replay settings (a 512-transition buffer, batch 1, one update per step, every proposed grasp a query);
- ``smoke``: a few episodes with a tiny network, for tests and for checking an installation;
- ``cliport-grasp``: the CLIPORT-Grasp baseline (:mod:`vlgrasp_agents.cliport`) with the schedule of
  ``default``: the whole top view as pixels, every cell x rotation of a 32 x 32 x 8 grid an action.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomllib

from vlgrasp_agents.common.dataclass_cli import add_dataclass_arguments, given_arguments

METHODS: dict[str, dict[str, Any]] = {
    # method name -> (fusion mode, CLIP-guided prior on or off)
    "vlg": {"mode": "vlg", "prior": False},
    "vlg-prior": {"mode": "vlg", "prior": True},
    "position-key": {"mode": "position_key", "prior": False},
    "film": {"mode": "film", "prior": False},
    # not a fusion of proposed grasps: a pixel-wise map over its own action grid (vlgrasp_agents.cliport)
    "cliport-grasp": {"mode": "cliport", "prior": False},
}
#: The method whose actions are the cells x rotations of a top-down grid rather than proposed grasps.
GRID_METHOD = "cliport-grasp"


def env_options(config: Mapping[str, Any]) -> dict[str, Any]:
    """The env options a run's policy was trained in and must act in: its crop source and, for the grid
    method, its action grid as the proposer (``config`` as saved in run folders and policy files)."""
    options: dict[str, Any] = {"crop_source": str(config.get("crop_source", "boxes"))}
    if config.get("method") == GRID_METHOD:
        from vlgrasp_agents.cliport import TopDownGraspGrid

        options["proposer"] = TopDownGraspGrid(
            int(config.get("action_cells", 32)), int(config.get("action_rotations", 8))
        )
    return options


class ConfigError(ValueError):
    """A config value, file or preset is wrong; the message names it."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run depends on (episode seeds included), so a run is reproducible."""

    method: str = field(
        default="vlg-prior",
        metadata={
            "help": "the policy to train (vlg-prior: chosen on held-out random scenes)",
            "choices": tuple(METHODS),
        },
    )
    stage1_episodes: int = field(default=250, metadata={"help": "stage I: 8 scattered objects, <= 5 grasps"})
    stage2_episodes: int = field(
        default=750, metadata={"help": "stage II: 15 cluttered objects, <= 8 grasps"}
    )
    seed: int = field(default=0, metadata={"help": "seeds episodes, network init and sampling"})
    split: str = field(
        default="seen", metadata={"help": "object split trained on", "choices": ("seen", "unseen")}
    )
    templates: str = field(
        default="train",
        metadata={"help": "instruction templates trained on", "choices": ("train", "novel", "all")},
    )
    robot: str = field(
        default="floating",
        metadata={"help": "the gripper: a floating Robotiq or a UR5e arm", "choices": ("floating", "ur5e")},
    )
    encoder: str = field(
        default="",
        metadata={
            "help": "embedded-encoder weights (.pt) to train with; empty: the default encoder (the "
            "single-modal ablation passes a classifier-trained one)"
        },
    )
    train_encoder: bool = field(
        default=False,
        metadata={
            "help": "start the encoder from random weights and train it with the policy (the "
            "w/o-pretraining ablation; crops enter the replay buffer); off: the frozen pretrained one"
        },
    )
    crop_source: str = field(
        default="boxes",
        metadata={
            "help": "what the policy sees: boxes (one crop per visible object, Ours), image (one "
            "whole-image crop, the Raw Image baseline) or grid (3 x 3 image cells, Raw Image Grids)",
            "choices": ("boxes", "image", "grid"),  # vlgrasp_env.perception.CROP_SOURCES
        },
    )
    action_cells: int = field(
        default=32, metadata={"help": "cliport-grasp: side of the top-down action grid (pixels of its image)"}
    )
    action_rotations: int = field(
        default=8, metadata={"help": "cliport-grasp: grasp rotations per grid cell (over 180 degrees)"}
    )
    width: int = field(default=256, metadata={"help": "fusion width"})
    heads: int = field(default=8, metadata={"help": "attention heads"})
    layers: int = field(default=1, metadata={"help": "cross-attention blocks"})
    grasp_hidden: int = field(default=256, metadata={"help": "first hidden size of the query MLP"})
    position_hidden: int = field(default=256, metadata={"help": "hidden size of the key position MLP"})
    # beyond the paper: on the synthetic grounding task the first pick was right 99% of the time after
    # 1,250 env steps with the mask and 18% without (benchmarks/results/synthetic_grounding_owner.json,
    # synthetic_grounding_paper_query_short.json)
    owner_attention: bool = field(
        default=True,
        metadata={"help": "each grasp attends only to the box of its object (off: the paper's fusion)"},
    )
    net_arch: tuple[int, ...] = field(default=(256,), metadata={"help": "hidden sizes of actor/critic heads"})
    learning_rate: float = field(default=3e-4, metadata={"help": "Adam step size"})
    gamma: float = field(default=0.99, metadata={"help": "discount"})
    tau: float = field(default=0.005, metadata={"help": "target network update rate"})
    ent_coef_init: float = field(default=0.2, metadata={"help": "initial entropy coefficient (learned)"})
    target_entropy_ratio: float = field(default=0.5, metadata={"help": "target entropy / log(valid grasps)"})
    buffer_size: int = field(default=10_000, metadata={"help": "replay buffer transitions"})
    batch_size: int = field(default=32, metadata={"help": "replay batch"})
    learning_starts: int = field(default=100, metadata={"help": "random valid grasps before learning"})
    train_freq: int = field(default=1, metadata={"help": "env steps between updates"})
    gradient_steps: int = field(default=1, metadata={"help": "gradient steps per update"})
    max_boxes: int = field(default=20, metadata={"help": "N of the padded layout"})
    train_grasps: int = field(default=48, metadata={"help": "grasp queries per training state (best first)"})
    # As many queries as in training: the policy never saw the proposer's lower-ranked grasps, and with all
    # 100 of them its sampling success on held-out scenes fell from 50% to 13% (benchmarks/results/
    # random_scenes_k48_sample.json vs random_scenes_modes.json)
    eval_grasps: int = field(default=48, metadata={"help": "grasp queries per state in validation"})
    prior_episodes: int = field(
        default=800, metadata={"help": "episodes with the CLIP-guided KL (vlg-prior)"}
    )
    prior_weight: float = field(default=1.0, metadata={"help": "weight of the CLIP-guided KL"})
    prior_scale: float = field(default=100.0, metadata={"help": "logit scale of the box similarity prior"})
    checkpoint_every: int = field(default=50, metadata={"help": "episodes between checkpoints"})
    validation_every: int = field(default=125, metadata={"help": "episodes between validations (0: off)"})
    validation_scenes: int = field(default=20, metadata={"help": "random stage-II scenes per validation"})
    torch_threads: int = field(default=1, metadata={"help": "torch threads (1 is fastest on 2 cores)"})
    actor_process: bool = field(
        default=True,
        metadata={
            "help": "act (env + policy copy) and validate in child processes, overlapping the updates; "
            "off: act and learn alternately in one process"
        },
    )

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"method {self.method!r} is not one of {', '.join(METHODS)}")
        if self.split not in ("seen", "unseen"):
            raise ConfigError(f"split {self.split!r} is not one of 'seen', 'unseen'")
        if self.templates not in ("train", "novel", "all"):
            raise ConfigError(f"templates {self.templates!r} is not one of 'train', 'novel', 'all'")
        if self.robot not in ("floating", "ur5e"):
            raise ConfigError(f"robot {self.robot!r} is not one of 'floating', 'ur5e'")
        from vlgrasp_env.perception import CROP_SOURCES

        if self.crop_source not in CROP_SOURCES:
            raise ConfigError(f"crop_source {self.crop_source!r} is not one of {', '.join(CROP_SOURCES)}")
        if self.train_encoder and METHODS[self.method]["prior"]:
            raise ConfigError(
                f"method {self.method!r} guides the policy with the pretrained encoder's grounding, which "
                "train_encoder replaces by random weights; use method 'vlg' (or another without the prior)"
            )
        if self.train_encoder and self.encoder:
            raise ConfigError(
                f"train_encoder starts from random weights, so encoder={self.encoder!r} would be ignored; "
                "give one of the two"
            )
        if self.method == GRID_METHOD:
            self._check_grid_method()
        positive = (
            "action_cells action_rotations "
            "width heads layers grasp_hidden position_hidden buffer_size batch_size train_freq "
            "gradient_steps max_boxes train_grasps eval_grasps checkpoint_every validation_scenes "
            "torch_threads"
        ).split()
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {value!r}")
        for name in (
            "stage1_episodes",
            "stage2_episodes",
            "learning_starts",
            "prior_episodes",
            "validation_every",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{name} must be an integer >= 0, got {value!r}")
        if self.total_episodes < 1:
            raise ConfigError("stage1_episodes + stage2_episodes must be >= 1")
        if self.width % self.heads:
            raise ConfigError(f"width {self.width} must be divisible by heads {self.heads}")
        if not 0 < self.gamma <= 1:
            raise ConfigError(f"gamma must be in (0, 1], got {self.gamma}")
        if self.learning_rate <= 0 or self.ent_coef_init <= 0:
            raise ConfigError("learning_rate and ent_coef_init must be > 0")
        if self.batch_size > self.buffer_size:
            raise ConfigError(f"batch_size {self.batch_size} exceeds buffer_size {self.buffer_size}")

    def _check_grid_method(self) -> None:
        """The grid method acts on every grid action and sees the whole image: the flags must say so."""
        k = self.grid_actions
        wrong = {
            "crop_source": (self.crop_source, "image"),
            "train_grasps": (self.train_grasps, k),
            "eval_grasps": (self.eval_grasps, k),
            "max_boxes": (self.max_boxes, 1),
            "train_encoder": (self.train_encoder, False),
            "encoder": (self.encoder, ""),
        }
        bad = {name: pair for name, pair in wrong.items() if pair[0] != pair[1]}
        if bad:
            listed = ", ".join(f"{name}={got!r} (needs {want!r})" for name, (got, want) in bad.items())
            raise ConfigError(
                f"method {GRID_METHOD!r} acts on all {k} cells x rotations of its grid "
                f"({self.action_cells}^2 x {self.action_rotations}) and sees the whole top view: {listed}; "
                f"start from --config {GRID_METHOD}"
            )
        if self.action_cells % 4:
            raise ConfigError(f"action_cells must be a multiple of 4, got {self.action_cells}")

    @property
    def grid_actions(self) -> int:
        """Actions of the grid method: action_cells^2 * action_rotations."""
        return self.action_cells * self.action_cells * self.action_rotations

    @property
    def total_episodes(self) -> int:
        return self.stage1_episodes + self.stage2_episodes

    def stage_of(self, episode: int) -> int:
        """Curriculum stage of episode ``episode`` (0-based)."""
        return 1 if episode < self.stage1_episodes else 2

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["net_arch"] = list(self.net_arch)
        return data

    def replace(self, **changes: Any) -> TrainConfig:
        return dataclasses.replace(self, **_coerce(changes))


#: Fields added after runs were first written, with the value those runs had: a ``config.json`` without
#: one resumes as it started, not with today's default.
FIELDS_ADDED_LATER: dict[str, Any] = {
    "actor_process": False,
    "owner_attention": False,
    "crop_source": "boxes",
    "encoder": "",
    "train_encoder": False,
    "action_cells": 32,
    "action_rotations": 8,
}

PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {
        "method": "vlg",
        "stage1_episodes": 500,
        "stage2_episodes": 1500,
        "width": 512,
        "heads": 8,
        "layers": 1,
        "buffer_size": 512,
        "batch_size": 1,
        "learning_starts": 1,
        "train_grasps": 100,
        "eval_grasps": 100,
        "owner_attention": False,
        "checkpoint_every": 100,
        "validation_every": 250,
    },
    "smoke": {
        "stage1_episodes": 2,
        "stage2_episodes": 2,
        "width": 16,
        "heads": 2,
        "grasp_hidden": 16,
        "position_hidden": 16,
        "net_arch": [16],
        "buffer_size": 64,
        "batch_size": 4,
        "learning_starts": 4,
        "train_grasps": 16,
        "eval_grasps": 16,
        "checkpoint_every": 2,
        "validation_every": 2,
        "validation_scenes": 1,
        "prior_episodes": 2,
    },
    "cliport-grasp": {
        "method": GRID_METHOD,
        "crop_source": "image",
        "max_boxes": 1,
        "train_grasps": 32 * 32 * 8,
        "eval_grasps": 32 * 32 * 8,
        "width": 8,
        "heads": 1,
        "net_arch": [16],
    },
}


def _field_types() -> dict[str, Any]:
    return typing.get_type_hints(TrainConfig)


def _coerce(values: dict[str, Any]) -> dict[str, Any]:
    """Check names and turn lists into tuples; unknown keys are an error naming them."""
    known = {f.name for f in fields(TrainConfig)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(f"unknown config keys {unknown}; valid keys: {sorted(known)}")
    out = dict(values)
    if "net_arch" in out:
        out["net_arch"] = tuple(int(v) for v in out["net_arch"])
    types = _field_types()
    for key, value in out.items():
        want = types[key]
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            out[key] = float(value)
        elif want in (int, float, str) and not isinstance(value, want):
            raise ConfigError(f"config key {key!r} must be {want.__name__}, got {value!r}")
        elif want is bool and not isinstance(value, bool):
            raise ConfigError(f"config key {key!r} must be true or false, got {value!r}")
        elif want is int and isinstance(value, bool):
            raise ConfigError(f"config key {key!r} must be int, got {value!r}")
    return out


def load_config(spec: str | os.PathLike[str] | None = None, **overrides: Any) -> TrainConfig:
    """A preset name (``default``, ``paper``, ``smoke``) or a JSON / TOML file, then ``overrides``."""
    base: dict[str, Any] = {}
    if spec is not None:
        name = str(spec)
        if name in PRESETS:
            base = dict(PRESETS[name])
        else:
            path = Path(name)
            if not path.is_file():
                raise ConfigError(f"--config {name!r} is neither a preset ({', '.join(PRESETS)}) nor a file")
            base = read_config_file(path)
    return TrainConfig(**_coerce({**base, **overrides}))


def read_config_file(path: Path) -> dict[str, Any]:
    """A JSON or TOML config file as a dict; :class:`ConfigError` names the file when it is not one."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except UnicodeDecodeError as error:
        raise ConfigError(f"config file {path} is not UTF-8 text") from error
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as error:
        raise ConfigError(
            f"config file {path} is not valid {'TOML' if path.suffix == '.toml' else 'JSON'}: {error}"
        ) from error
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path} must hold a table/object of config keys")
    data.pop("preset", None)
    return data


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """One ``--flag`` per :class:`TrainConfig` field (default None: 'not given')."""
    add_dataclass_arguments(parser, TrainConfig)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The config a parsed ``vlgrasp train`` command line asks for."""
    return load_config(getattr(args, "config", None), **given_arguments(args, TrainConfig))
