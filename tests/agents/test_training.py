"""Training: config and flags, a run folder, kill-and-resume equal to an uninterrupted run, bad files."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import fields
from pathlib import Path

import pytest

from tests.agents._damage import RunsCode, flip_byte_in_largest_member
from vlgrasp_agents.cli import main
from vlgrasp_agents.training import CheckpointError, ConfigError, TrainConfig, load_config, train
from vlgrasp_agents.training.config import add_config_arguments, config_from_args
from vlgrasp_agents.training.curves import moving_average, plot_runs

SMOKE = {"stage1_episodes": 2, "stage2_episodes": 2, "checkpoint_every": 2}


def test_every_config_field_is_a_flag_and_flags_override_the_preset() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--config")
    add_config_arguments(parser)
    flags = {a.dest for a in parser._actions}
    assert {f.name for f in fields(TrainConfig)} <= flags
    args = parser.parse_args(["--config", "paper", "--seed", "3", "--net-arch", "64", "64"])
    config = config_from_args(args)
    assert (config.width, config.stage1_episodes, config.stage2_episodes) == (512, 500, 1500)
    assert config.seed == 3 and config.net_arch == (64, 64)
    assert config.actor_process  # on by default; the single-process path is one flag away
    assert not config_from_args(parser.parse_args(["--no-actor-process"])).actor_process


def test_config_files_and_bad_values_name_the_problem(tmp_path: Path) -> None:
    (tmp_path / "a.json").write_text(json.dumps({"width": 64, "heads": 4}))
    (tmp_path / "b.toml").write_text('method = "film"\nbatch_size = 8\n')
    assert load_config(tmp_path / "a.json").width == 64
    assert load_config(tmp_path / "b.toml").method == "film"
    with pytest.raises(ConfigError, match="neither a preset"):
        load_config(tmp_path / "missing.json")
    (tmp_path / "c.json").write_text(json.dumps({"widht": 64}))
    with pytest.raises(ConfigError, match="widht"):
        load_config(tmp_path / "c.json")
    with pytest.raises(ConfigError, match="method"):
        TrainConfig(method="dqn")
    with pytest.raises(ConfigError, match="divisible"):
        TrainConfig(width=100, heads=8)
    with pytest.raises(ConfigError, match="batch_size"):
        load_config(None, batch_size=0)
    with pytest.raises(ConfigError, match="must be int"):
        load_config(None, width="wide")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("train") / "run"
    train(load_config("smoke", **SMOKE), run, progress=False)
    return run


def test_a_run_folder_holds_config_logs_checkpoint_and_policies(uninterrupted: Path) -> None:
    for name in (
        "config.json",
        "episodes.csv",
        "validation.csv",
        "checkpoint.pt",
        "best_policy.pt",
        "final_policy.pt",
        "summary.json",
    ):
        assert (uninterrupted / name).is_file(), name
    assert any((uninterrupted / "tb").iterdir())
    rows = (uninterrupted / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 4
    assert [r.split(",")[1] for r in rows[1:]] == ["1", "1", "2", "2"]
    summary = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["episodes"] == 4 and summary["wall_s"] > 0
    assert summary["timings"]["steps"] == summary["timesteps"]
    # acting ran in the actor process: its env time came back with the episodes
    assert summary["config"]["actor_process"] and summary["timings"]["resets"] == 4
    assert summary["timings"]["env_step_s"] > 0 and summary["timings"]["learner_wait_s"] > 0


def test_the_single_process_path_trains_the_same_schedule(tmp_path: Path) -> None:
    config = load_config("smoke", **SMOKE, actor_process=False, validation_every=0)
    run = train(config, tmp_path / "run", progress=False)
    rows = (run / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 4 and [r.split(",")[2] for r in rows[1:]] == ["0", "1", "2", "3"]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["timings"]["steps"] == summary["timesteps"]
    assert summary["timings"]["learner_wait_s"] == 0.0


def test_a_raw_image_grids_run_trains_on_grid_cells(tmp_path: Path) -> None:
    config = load_config("smoke", **SMOKE, actor_process=False, validation_every=0, crop_source="grid")
    run = train(config, tmp_path / "run", progress=False)
    assert json.loads((run / "config.json").read_text())["crop_source"] == "grid"
    assert len((run / "episodes.csv").read_text().splitlines()) == 1 + 4
    with pytest.raises(ConfigError, match="crop_source 'pixels'"):
        load_config("smoke", crop_source="pixels")


def test_a_run_trains_with_the_encoder_its_config_names(tmp_path: Path) -> None:
    import torch

    from vlgrasp_agents.encoders.embedded import EmbeddedEncoder, EmbeddedEncoderConfig
    from vlgrasp_agents.encoders.image_tower import ImageTowerConfig
    from vlgrasp_agents.encoders.text_tower import sha256_of
    from vlgrasp_agents.sac.agent import SACGraspAgent

    torch.manual_seed(0)
    small = EmbeddedEncoderConfig(
        dim=32, image=ImageTowerConfig(input_size=32, stem_width=8, widths=(16, 32), out_dim=32)
    )
    weights = EmbeddedEncoder(small).save(tmp_path / "encoder.pt")
    config = load_config("smoke", **SMOKE, validation_every=0, encoder=str(weights))
    run = train(config, tmp_path / "run", progress=False)  # the actor process loads it too
    assert json.loads((run / "summary.json").read_text())["encoder_sha256"] == sha256_of(weights)
    agent = SACGraspAgent.load(run / "final_policy.pt")  # the policy file names its encoder
    assert agent.encoder.encoder.dim == 32


def test_a_child_error_surfaces_with_its_traceback_and_waits_are_bounded() -> None:
    import operator

    from vlgrasp_agents.training.actor import Channel, Worker, WorkerError

    failing = Worker("probe", operator.truediv, 0)  # called as truediv(channel, 0): a TypeError
    try:
        with pytest.raises(WorkerError, match=r"(?s)probe process failed.*TypeError"):
            failing.recv(timeout=240)
    finally:
        failing.close()
    silent = Worker("probe", Channel.recv)  # waits for a message that never comes
    try:
        with pytest.raises(WorkerError, match="sent nothing for 1 s"):
            silent.recv(timeout=1)
        silent.conn.close()  # the learner is gone: the child must exit, not linger
        silent.process.join(timeout=120)
        assert silent.process.exitcode == 0
    finally:
        if silent.process.is_alive():
            silent.process.kill()


def test_a_killed_run_resumes_to_the_same_episodes(uninterrupted: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in SMOKE.items()]
    command = [
        sys.executable,
        "-m",
        "vlgrasp_agents.cli",
        "train",
        "--config",
        "smoke",
        "--run-dir",
        str(run),
        "--quiet",
        *flags,
    ]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    try:
        while not (run / "checkpoint.pt").exists():
            assert process.poll() is None, "training ended before its first checkpoint"
            assert time.monotonic() < deadline, "no checkpoint within 240 s"
            time.sleep(0.05)
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait(timeout=30)
    assert not (run / "summary.json").exists(), "the run finished before it was killed"
    assert main(["train", "--resume", str(run), "--quiet"]) == 0
    assert (run / "episodes.csv").read_text() == (uninterrupted / "episodes.csv").read_text()
    assert json.loads((run / "summary.json").read_text())["episodes"] == 4


def test_resume_refuses_a_damaged_or_missing_checkpoint(uninterrupted: Path, tmp_path: Path) -> None:
    run = tmp_path / "copy"
    run.mkdir()
    (run / "config.json").write_text((uninterrupted / "config.json").read_text())
    with pytest.raises(CheckpointError, match="no checkpoint"):
        train(None, run, resume=True, progress=False)
    data = (uninterrupted / "checkpoint.pt").read_bytes()
    (run / "checkpoint.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="damaged"):
        train(None, run, resume=True, progress=False)
    member = flip_byte_in_largest_member(uninterrupted / "checkpoint.pt", run / "checkpoint.pt")
    with pytest.raises(CheckpointError, match=rf"checkpoint\.pt is damaged.*{member}.*CRC"):
        train(None, run, resume=True, progress=False)
    marker = tmp_path / "ran"
    import torch

    torch.save({"format": "vlgrasp-train-checkpoint/1", "progress": RunsCode(marker)}, run / "checkpoint.pt")
    with pytest.raises(CheckpointError, match=r"posix\.system"):
        train(None, run, resume=True, progress=False)
    assert not marker.exists()
    with pytest.raises(FileExistsError, match="--resume"):
        train(load_config("smoke"), run, progress=False)


def _copy_run(source: Path, target: Path) -> Path:
    import shutil

    shutil.copytree(source, target, ignore=shutil.ignore_patterns("tb", ".lock"))
    return target


def test_resume_refuses_logs_that_lost_rows_the_checkpoint_has_written(
    uninterrupted: Path, tmp_path: Path
) -> None:
    cut = _copy_run(uninterrupted, tmp_path / "cut")
    text = (cut / "episodes.csv").read_text()
    third_row = text.index("\n", text.index("\n", text.index("\n") + 1) + 1)  # after episodes 0 and 1
    (cut / "episodes.csv").write_text(text[: third_row + 5])  # episode 2's row cut mid-row, 3's gone
    with pytest.raises(CheckpointError, match=r"episodes\.csv lacks the rows of episodes 2, 3"):
        train(None, cut, resume=True, progress=False)
    assert (cut / "episodes.csv").read_text() == text[: third_row + 5]  # refused: nothing rewritten
    gone = _copy_run(uninterrupted, tmp_path / "gone")
    (gone / "episodes.csv").unlink()
    with pytest.raises(CheckpointError, match=r"episodes\.csv is missing"):
        train(None, gone, resume=True, progress=False)
    garbage = _copy_run(uninterrupted, tmp_path / "garbage")
    (garbage / "config.json").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match=r"config\.json is not UTF-8"):
        train(None, garbage, resume=True, progress=False)
    (garbage / "config.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match=r"config\.json must hold a table"):
        train(None, garbage, resume=True, progress=False)


def test_plot_draws_a_log_cut_mid_row_and_says_what_it_left_out(uninterrupted: Path, tmp_path: Path) -> None:
    cut = _copy_run(uninterrupted, tmp_path / "cut")
    text = (cut / "episodes.csv").read_text()
    (cut / "episodes.csv").write_text(text[:-7])  # the last row loses its end: a kill mid-write
    with pytest.warns(UserWarning, match=r"left out line\(s\) \[5\]"):
        out = plot_runs([cut], tmp_path / "cut.png", window=2)
    assert out.stat().st_size > 5_000


def test_a_second_training_on_a_folder_in_use_is_refused_naming_the_holder(tmp_path: Path) -> None:
    from vlgrasp_agents.training.run_lock import RunFolderLocked, run_folder_lock

    run = tmp_path / "run"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\n"
            "from vlgrasp_agents.training.run_lock import run_folder_lock\n"
            f"with run_folder_lock({str(run)!r}):\n"
            "    print('held', flush=True)\n"
            "    time.sleep(120)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(RunFolderLocked, match=rf"in use by pid {holder.pid} "):
            train(load_config("smoke", **SMOKE), run, progress=False)
        assert sorted(p.name for p in run.iterdir()) == [".lock"]  # the refused run wrote nothing
        (run / "config.json").write_text(json.dumps(load_config("smoke", **SMOKE).to_dict()))
        with pytest.raises(RunFolderLocked, match=rf"in use by pid {holder.pid} "):  # a --resume too
            train(None, run, resume=True, progress=False)
    finally:
        holder.kill()
        holder.wait(timeout=30)
    with run_folder_lock(run):  # its holder was killed: the lock is free again (the file stays)
        assert (run / ".lock").read_text().startswith('{"pid": ' + str(os.getpid()))


def test_plot_draws_the_curves_of_runs(uninterrupted: Path, tmp_path: Path) -> None:
    out = plot_runs([uninterrupted], tmp_path / "curve.png", window=2)
    assert out.stat().st_size > 5_000
    named = plot_runs([uninterrupted], tmp_path / "named.png", window=2, labels=["Ours"])
    assert named.read_bytes() != out.read_bytes()  # the legend names the line
    with pytest.raises(ValueError, match="1 labels for 2 runs"):
        plot_runs([uninterrupted, uninterrupted], tmp_path / "bad.png", labels=["Ours"])
    assert moving_average(__import__("numpy").array([1.0, 0.0, 1.0, 1.0]), 2).tolist() == [1.0, 0.5, 0.5, 1.0]


def test_a_trained_policy_evaluates_through_the_registry_and_the_cli(
    uninterrupted: Path, tmp_path: Path
) -> None:
    from vlgrasp_agents.registry import make_policy
    from vlgrasp_agents.sac.agent import AgentFileError, SACGraspAgent
    from vlgrasp_env.testcases import list_test_cases

    policy_file = uninterrupted / "final_policy.pt"
    agent = make_policy("vlg", seed=0, checkpoint=str(policy_file))
    assert isinstance(agent, SACGraspAgent) and agent.max_grasps == 16
    with pytest.raises(AgentFileError, match="SHA-256"):
        SACGraspAgent.load(policy_file, sha256="0" * 64)
    beside_other = SACGraspAgent.load(policy_file).save(tmp_path / "other.pt", encoder_sha256="f" * 64)
    with pytest.raises(AgentFileError, match=r"trained beside the encoder with SHA-256 f{64}"):
        SACGraspAgent.load(beside_other)
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS, EmbeddedEncoder, EmbeddedEncoderConfig
    from vlgrasp_agents.encoders.image_tower import ImageTowerConfig

    other = EmbeddedEncoder(
        EmbeddedEncoderConfig(
            dim=32, image=ImageTowerConfig(input_size=32, stem_width=8, widths=(16,), out_dim=32)
        )
    ).save(tmp_path / "other_encoder.pt")
    with pytest.raises(AgentFileError, match="no encoder weights at"):
        SACGraspAgent.load(policy_file, encoder_weights=tmp_path / "none.pt")
    with pytest.raises(AgentFileError, match="not these weights"):
        make_policy("vlg", seed=0, checkpoint=str(policy_file), encoder=str(other))
    assert make_policy("vlg", seed=0, checkpoint=str(policy_file), encoder=str(DEFAULT_WEIGHTS)).encoder
    broken = tmp_path / "broken.pt"
    broken.write_bytes(policy_file.read_bytes()[:1000])
    with pytest.raises(AgentFileError, match=r"broken\.pt"):
        SACGraspAgent.load(broken)
    out = tmp_path / "result.json"
    case = str(list_test_cases("seen")[0])
    args = [
        "evaluate",
        "vlg",
        "--checkpoint",
        str(policy_file),
        "--cases",
        case,
        "--runs",
        "1",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    result = json.loads(out.read_text())
    assert result["splits"]["seen"]["episodes"] == 1
    assert 1 <= result["runs"][0]["grasps"] <= 8


def test_a_discrete_sac_zip_loads_as_an_agent(tmp_path: Path) -> None:
    import gymnasium as gym
    import numpy as np

    from vlgrasp_agents.common.synthetic import SyntheticGroundingEnv
    from vlgrasp_agents.sac import DiscreteSAC
    from vlgrasp_agents.sac.agent import SACGraspAgent

    env = SyntheticGroundingEnv(
        max_boxes=20,
        max_grasps=10,
        n_objects=(2, 4),
        feature_dim=512,
        grasps_per_object=(1, 2),
        stray_grasps=(0, 2),
    )
    tiny = {
        "fusion_kwargs": {"width": 16, "heads": 2, "grasp_hidden": 16, "position_hidden": 16},
        "net_arch": [16],
    }
    model = DiscreteSAC("VLGPolicy", env, policy_kwargs=tiny, learning_starts=5, batch_size=4, seed=0)
    model.save(tmp_path / "model.zip")
    agent = SACGraspAgent.load(tmp_path / "model.zip", max_grasps=50)
    native = gym.make("VLGraspClutter-v0")
    try:
        obs, _ = native.reset(seed=0)
        mask = native.unwrapped.action_masks()
        assert mask[agent.act(obs, mask)]
        assert agent.last_probs is not None and np.isclose(agent.last_probs.sum(), 1.0, atol=1e-5)
    finally:
        native.close()


def test_avoid_failed_passes_over_a_grasp_that_lifted_nothing(uninterrupted: Path) -> None:
    import numpy as np

    from vlgrasp_agents.sac.agent import SACGraspAgent

    agent = SACGraspAgent.load(uninterrupted / "final_policy.pt", avoid_failed=True)
    rng = np.random.default_rng(0)
    k = 12
    positions = np.column_stack([np.linspace(0.35, 0.65, k), np.zeros(k), np.full(k, 0.03)])
    observation = {
        "crops": rng.integers(0, 255, (3, 64, 64, 3), dtype=np.uint8),
        "box_positions": np.array([[0.4, 0.0, 0.03], [0.5, 0.0, 0.03], [0.6, 0.0, 0.03]], np.float32),
        "instruction": "give me the banana",
        "grasps": np.column_stack([positions, np.tile([0.0, 0.0, 0.0, 1.0], (k, 1))]).astype(np.float32),
        "box_grasp_map": np.ones((3, k), dtype=np.int8),
    }
    mask = np.ones(agent.max_grasps, dtype=bool)
    mask[k:] = False
    agent.reset(0)
    first = agent.act(observation, mask)
    second = agent.act(observation, mask)  # same boxes: the first attempt lifted nothing
    assert second != first
    agent.reset(0)
    assert agent.act(observation, mask) == first  # a new episode forgets
    greedy = SACGraspAgent.load(uninterrupted / "final_policy.pt")
    assert greedy.act(observation, mask) == greedy.act(observation, mask) == first


def test_training_pins_torch_and_mkl_to_avx2_kernels_before_torch_loads() -> None:
    from vlgrasp_agents.common.reproducible import _has_avx2

    if not _has_avx2():
        pytest.skip("pinning needs a CPU with AVX2")
    code = (
        "import json, os, sys\n"
        "os.environ['MKL_CBWR'] = 'COMPATIBLE'  # the user's own setting is kept\n"
        "os.environ.pop('ATEN_CPU_CAPABILITY', None)\n"
        "from vlgrasp_agents.common.reproducible import kernel_settings, pin_cpu_kernels\n"
        "print(json.dumps([pin_cpu_kernels(), kernel_settings()]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    pinned, settings = json.loads(done.stdout.strip().splitlines()[-1])
    assert pinned == {"MKL_CBWR": "COMPATIBLE", "ATEN_CPU_CAPABILITY": "avx2"}
    assert settings == {"torch_cpu_capability": "AVX2", "mkl_cbwr": "COMPATIBLE"}


def test_a_run_records_the_kernels_it_trained_with(uninterrupted: Path) -> None:
    summary = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["torch_cpu_capability"] and "mkl_cbwr" in summary
