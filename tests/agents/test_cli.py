import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from vlgrasp_agents.cli import main, resolve_cases


def test_version_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["version"]) == 0
    assert capsys.readouterr().out.startswith("vlgrasp ")


def test_demo_writes_a_gif_an_mp4_and_a_summary(tmp_path: Path) -> None:
    assert main(["demo", "--policy", "random", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert 1 <= summary["motions"] <= 8
    assert summary["instruction"] and summary["targets"]
    frames = imageio.mimread(tmp_path / "episode.gif", memtest=False)
    # a start frame, a chosen frame and an outcome frame per grasp, phases while grasping, a final frame
    assert len(frames) >= 2 * summary["motions"] + 2
    assert len(frames) == summary["frames"]
    assert frames[0].shape[0] >= 480
    assert (tmp_path / "episode.mp4").stat().st_size > 10_000


def test_demo_on_a_random_scene_with_an_instruction(tmp_path: Path) -> None:
    args = ["demo", "--policy", "random", "--out", str(tmp_path), "--instruction", "give me the banana"]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["instruction"] == "give me the banana"
    assert summary["targets"] == ["banana"]


def test_cases_expand_splits_and_refuse_missing_files(tmp_path: Path) -> None:
    assert len(resolve_cases(["seen"])) == 10
    assert len(resolve_cases(["unseen"])) == 5
    assert len(resolve_cases(["heavy"])) == 5
    with pytest.raises(SystemExit, match="no arrangement file"):
        resolve_cases([str(tmp_path / "nope.txt")])


def test_heavy_cases_are_played_with_their_budget_of_50_grasps(tmp_path: Path) -> None:
    out = tmp_path / "heavy.json"
    heavy = str(resolve_cases(["heavy"])[3])
    assert main(["evaluate", "random", "--cases", heavy, "--runs", "1", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert list(result["splits"]) == ["heavy"] and 1 <= result["runs"][0]["grasps"] <= 50
    assert result["grasp_budgets"] == {"heavy": 50}


THINKGRASP = Path(__file__).parents[1] / "data" / "thinkgrasp_heavy_unseen"


def test_a_file_of_30_objects_is_heavy_clutter_wherever_it_lies(tmp_path: Path) -> None:
    import shutil

    from vlgrasp_agents.cli import case_set, grasp_budget_of

    copy = tmp_path / "elsewhere.txt"
    shutil.copy(resolve_cases(["heavy"])[0], copy)
    assert case_set(copy) == "heavy" and case_set(THINKGRASP / "case04-fruit.txt") == "heavy"
    assert case_set(resolve_cases(["seen"])[0]) == "seen"
    assert case_set(resolve_cases(["unseen"])[0]) == "unseen"
    fifteen = tmp_path / "fifteen.txt"
    shutil.copy(resolve_cases(["unseen"])[0], fifteen)
    assert case_set(fifteen) == "seen"  # 15 objects outside the shipped folders: the 8-grasp budget
    assert grasp_budget_of("heavy") == 50 and grasp_budget_of("seen") == 8
    assert grasp_budget_of("heavy", 3) == grasp_budget_of("seen", 3) == 3


def test_the_grasp_budget_option_ends_every_episode_after_that_many_grasps(tmp_path: Path) -> None:
    out = tmp_path / "budget.json"
    case = str(THINKGRASP / "case02-container.txt")
    args = ["evaluate", "random", "--cases", case, "--runs", "1", "--workers", "1", "--grasp-budget", "2"]
    assert main([*args, "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["grasp_budgets"] == {"heavy": 2} and 1 <= result["runs"][0]["grasps"] <= 2
    with pytest.raises(SystemExit):
        main(["evaluate", "random", "--cases", case, "--grasp-budget", "0"])


def test_unknown_command_exits_with_usage() -> None:
    with pytest.raises(SystemExit) as excinfo:
        main(["no-such-command"])
    assert excinfo.value.code == 2


def test_clip_grounding_takes_other_encoder_weights_and_other_policies_refuse_them(tmp_path: Path) -> None:
    from vlgrasp_agents.encoders.embedded import DEFAULT_WEIGHTS, GROUNDING_WEIGHTS

    case = str(resolve_cases(["seen"])[0])
    plain, given = tmp_path / "plain.json", tmp_path / "given.json"
    common = ["evaluate", "clip-grounding", "--cases", case, "--runs", "1", "--workers", "1"]
    assert main([*common, "--out", str(plain)]) == 0
    assert main([*common, "--encoder", str(GROUNDING_WEIGHTS), "--out", str(given)]) == 0
    with_weights = json.loads(given.read_text())
    assert with_weights["encoder"] == str(GROUNDING_WEIGHTS)
    # the default is the grounding encoder: the same weights, the same episode
    assert with_weights["runs"] == json.loads(plain.read_text())["runs"]
    with pytest.raises(SystemExit, match="does not take --encoder"):
        main(["evaluate", "random", "--cases", case, "--runs", "1", "--encoder", str(DEFAULT_WEIGHTS)])
    with pytest.raises(SystemExit, match=r"missing\.pt"):
        main([*common, "--encoder", str(tmp_path / "missing.pt")])


def test_a_policy_module_evaluates_with_two_workers(tmp_path: Path) -> None:
    out = tmp_path / "highest.json"
    case = str(resolve_cases(["seen"])[0])
    args = ["evaluate", "highest", "--policy-module", "examples.highest_grasp", "--cases", case]
    assert main([*args, "--runs", "2", "--workers", "2", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["policy"] == "highest" and len(result["runs"]) == 2
    assert all(run["end_reason"] for run in result["runs"])  # every episode says why it ended
    with pytest.raises(SystemExit, match="--policy-module no_such_module: cannot import it"):
        main(["evaluate", "highest", "--policy-module", "no_such_module", "--cases", case])


def test_an_entry_point_policy_evaluates_with_two_workers(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    dist = tmp_path / "site" / "highest_plugin-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: highest-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[vlgrasp.policies]\nhigh = examples.highest_grasp:make_highest\n")
    out = tmp_path / "high.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path / "site"), str(root)])}
    case = str(resolve_cases(["seen"])[0])
    command = [sys.executable, "-m", "vlgrasp_agents.cli", "evaluate", "high", "--cases", case]
    done = subprocess.run(
        [*command, "--runs", "2", "--workers", "2", "--out", str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(out.read_text())["policy"] == "high"


def test_user_errors_are_one_line_and_bad_flags_are_refused_first(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    case = str(resolve_cases(["seen"])[0])
    for runs in ("0", "-1"):
        with pytest.raises(SystemExit) as refused:
            main(["evaluate", "random", "--cases", case, "--runs", runs])
        assert refused.value.code == 2
    assert "must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="is a folder; give a file name"):
        main(["evaluate", "random", "--cases", case, "--runs", "1", "--out", str(tmp_path)])
    (tmp_path / "config.json").write_bytes(b"\xff\xfe garbage")
    assert main(["train", "--resume", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "config.json is not UTF-8" in err and "Traceback" not in err
    with pytest.raises(SystemExit, match=r"config\.json is damaged, not a readable policy file"):
        main(["evaluate", "vlg", "--checkpoint", str(tmp_path / "config.json"), "--cases", case])


def test_help_and_version_do_not_import_torch() -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from vlgrasp_agents.cli import main\n"
        "for argv in (['--help'], ['--version'], ['train', '--help'], ['evaluate', '--help']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit:\n"
        "        pass\n"
        "heavy = ('torch', 'open3d', 'numba', 'stable_baselines3', 'pybullet')\n"
        "heavy = [m for m in heavy if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "vlgrasp " in done.stdout and "--policy-module" in done.stdout
    assert "(default: )" not in done.stdout and "{floating,ur5e}" in done.stdout


def test_without_the_agents_extra_a_command_says_which_extra_to_install() -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "sys.modules['torch'] = None  # as if torch were not installed\n"
        "from vlgrasp_agents.cli import main\n"
        "sys.exit(main(['evaluate', 'random', '--cases', 'seen', '--runs', '1', '--workers', '1']))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr[-2000:]
    assert "pip install 'vlgrasp[agents]'" in done.stderr and "Traceback" not in done.stderr


def test_same_named_files_of_two_folders_keep_their_own_runs(tmp_path: Path) -> None:
    import shutil

    source = resolve_cases(["seen"])[0]
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        shutil.copy(source, tmp_path / folder / "h00.txt")
    out = tmp_path / "both.json"
    cases = [str(tmp_path / "a" / "h00.txt"), str(tmp_path / "b" / "h00.txt")]
    assert (
        main(["evaluate", "random", "--cases", *cases, "--runs", "1", "--workers", "1", "--out", str(out)])
        == 0
    )
    per_case = json.loads(out.read_text())["splits"]["seen"]["per_case"]
    assert sorted(per_case) == ["a/h00", "b/h00"] and all(row["runs"] == 1 for row in per_case.values())


def test_the_cli_knows_every_acting_mode() -> None:
    from vlgrasp_agents.cli import ACTING_MODES
    from vlgrasp_agents.sac.agent import ACTING_MODES as AGENT_MODES

    assert ACTING_MODES == tuple(AGENT_MODES)


def test_a_policy_file_acts_in_its_recorded_mode_unless_told_otherwise(tmp_path: Path) -> None:
    from vlgrasp_agents.agents import DEFAULT_AGENT
    from vlgrasp_agents.registry import make_policy
    from vlgrasp_agents.sac.agent import SACGraspAgent

    selected = SACGraspAgent.load(DEFAULT_AGENT).save(tmp_path / "p.pt", acting_mode="greedy-avoid")
    assert make_policy("vlg", checkpoint=str(selected)).acting_mode == "greedy-avoid"
    assert make_policy("vlg", checkpoint=str(selected), acting="sample").acting_mode == "sample"
    with pytest.raises(ValueError, match="acting= or deterministic="):
        make_policy("vlg", checkpoint=str(selected), acting="sample", deterministic=True)
    out = tmp_path / "r.json"
    case = str(resolve_cases(["seen"])[0])
    args = ["evaluate", "vlg", "--checkpoint", str(selected), "--acting", "sample", "--cases", case]
    assert main([*args, "--runs", "1", "--workers", "1", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["acting"] == "sample"


def test_a_policy_registered_under_the_main_guard_reaches_the_workers(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    script = tmp_path / "my_eval.py"
    case = str(resolve_cases(["seen"])[0])
    script.write_text(
        "import functools, sys\n"
        "from examples.highest_grasp import HighestGrasp\n"
        "from vlgrasp_agents.evaluation import PolicySpec, evaluate, make_eval_env\n"
        "from vlgrasp_agents.registry import register_policy\n"
        "def make_mine(seed=0):\n"
        "    return HighestGrasp()\n"
        "if __name__ == '__main__':\n"
        "    register_policy('mine', make_mine)\n"
        "    env = functools.partial(make_eval_env, split='seen')\n"
        f"    report = evaluate(env, PolicySpec('mine'), [{case!r}], runs=2, workers=2, progress=False)\n"
        "    print('episodes', len(report.episodes))\n"
        "    register_policy('lambda', lambda seed=0: HighestGrasp())\n"
        "    try:\n"
        f"        evaluate(env, PolicySpec('lambda'), [{case!r}], runs=2, workers=2, progress=False)\n"
        "    except TypeError as error:\n"
        "        print('refused', error)\n"
    )
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": str(root)}
    done = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "episodes 2" in done.stdout
    assert "refused policy 'lambda' is registered by the running script" in done.stdout
