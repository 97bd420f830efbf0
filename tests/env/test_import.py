"""The environment package must stay usable without torch."""

import subprocess
import sys


def test_import_vlgrasp_env_does_not_import_torch() -> None:
    code = (
        "import sys, gymnasium as gym, vlgrasp_env\n"
        "for env_id in vlgrasp_env.ENV_IDS:\n"
        "    gym.spec(env_id)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in {'torch', 'stable_baselines3'})\n"
        "print(','.join(bad))\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, f"vlgrasp_env imported {result.stdout.strip()} {result.stderr}"


def test_version_is_a_string() -> None:
    import vlgrasp_env

    assert isinstance(vlgrasp_env.__version__, str) and vlgrasp_env.__version__
