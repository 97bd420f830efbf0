"""``vlgrasp demo``: one episode as a video a person wants to watch (GIF and MP4).

Each frame has two panels, 480 px tall: on the left the table from the front (640 x 480) while the gripper
approaches, closes and lifts; on the right the top-down camera with every detected box, coloured by how much
the chosen grasp attends to it (the paper's Fig. 6 for the VLG agent; the box similarity for CLIP
Grounding), the chosen grasp drawn as its jaw line, and the instruction, attempt and outcome written above.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vlgrasp_env import camera as cam
from vlgrasp_env.atomic import atomic_path

PANEL = 480
HEADER = 64  # 480 + 64 = 544: both sides of an MP4 frame must be multiples of 16
SCENE_WIDTH = 640
#: Frames per phase of a grasp (the GIF shows each for ``1 / fps`` seconds).
PHASES = ("pre-grasp", "descended", "closed", "lifted")


def demo_camera() -> cam.Camera:
    """A closer front view than the env's render frame, so objects and gripper fill the picture."""
    return cam.Camera(
        width=SCENE_WIDTH,
        height=PANEL,
        fov_deg=42.0,
        eye=(0.05, 0.0, 0.62),
        target=(0.52, 0.0, 0.02),
        near=0.05,
        far=3.0,
        name="demo",
    )


def heat_colour(value: float) -> tuple[int, int, int]:
    """Blue (0) to red (1), RGB."""
    v = float(np.clip(value, 0.0, 1.0))
    return int(255 * v), int(80 + 100 * (1 - abs(2 * v - 1))), int(255 * (1 - v))


def _text(image: NDArray[np.uint8], text: str, origin: tuple[int, int], scale: float = 0.6) -> None:
    # the outline is the same glyphs shifted, not a thicker stroke: OpenCV's advance grows with thickness
    x, y = origin
    for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1), (1, 1)):
        cv2.putText(image, text, (x + dx, y + dy), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(image, text, origin, cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)


@dataclass
class StepView:
    """What the top-down panel shows for one decision."""

    top: NDArray[np.uint8]
    boxes: NDArray[np.int64]
    box_weights: NDArray[np.float64]
    grasp_pixels: NDArray[np.float64] | None  # (2, 2): the two jaw ends, (col, row)
    status: str = ""
    weights_label: str = "attention"
    extra: dict[str, Any] = field(default_factory=dict)


def top_panel(view: StepView, size: int = PANEL) -> NDArray[np.uint8]:
    """The top-down image scaled to ``size`` with boxes, weights and the chosen grasp drawn."""
    h, w = view.top.shape[:2]
    scale = size / max(h, w)
    resized = cv2.resize(view.top, (int(w * scale), int(h * scale)), interpolation=cv2.INTER_NEAREST)
    panel: NDArray[np.uint8] = np.ascontiguousarray(resized, dtype=np.uint8)
    weights = view.box_weights
    top = float(weights.max()) if weights.size and weights.max() > 0 else 1.0
    for i, (x0, y0, x1, y1) in enumerate(view.boxes):
        value = float(weights[i] / top) if weights.size else 0.0
        colour = heat_colour(value)
        p0 = (int(x0 * scale), int(y0 * scale))
        p1 = (int(x1 * scale) - 1, int(y1 * scale) - 1)
        cv2.rectangle(panel, p0, p1, colour, 1 + int(3 * value), cv2.LINE_AA)
        if weights.size:
            _text(panel, f"{weights[i]:.2f}", (p0[0] + 2, p0[1] + 14), 0.4)
    if view.grasp_pixels is not None:
        a, b = (view.grasp_pixels * scale).astype(int)
        cv2.line(panel, tuple(a), tuple(b), (255, 255, 0), 3, cv2.LINE_AA)
        for end in (a, b):
            cv2.circle(panel, tuple(end), 5, (255, 255, 0), -1, cv2.LINE_AA)
    _text(panel, f"top-down view; box colour: {view.weights_label}", (8, size - 12), 0.45)
    return panel


def compose(scene: NDArray[np.uint8], view: StepView, instruction: str, status: str) -> NDArray[np.uint8]:
    """Scene panel beside the top-down panel, with instruction and status on a band across the top."""
    right = top_panel(view)
    left = cv2.resize(scene, (SCENE_WIDTH, PANEL)) if scene.shape[:2] != (PANEL, SCENE_WIDTH) else scene
    panels = np.concatenate([left, right], axis=1)
    header = np.full((HEADER, panels.shape[1], 3), 30, dtype=np.uint8)
    _text(header, f'"{instruction}"', (12, 24), 0.7)
    _text(header, status, (12, 48), 0.55)
    return np.concatenate([header, panels], axis=0)


def grasp_jaw_pixels(
    camera: cam.Camera, position: NDArray[np.float64], quaternion: NDArray[np.float64], width: float
) -> NDArray[np.float64]:
    """Pixels of the two jaw tips of a grasp in ``camera`` (the closing axis is the grasp frame's x)."""
    from scipy.spatial.transform import Rotation

    axis = Rotation.from_quat(quaternion).apply([1.0, 0.0, 0.0])
    half = max(float(width), 0.02) / 2 + 0.01
    ends = np.stack([position - axis * half, position + axis * half])
    return camera.project(ends)


def _box_weights(policy: Any, observation: dict[str, Any], action: int) -> tuple[NDArray[np.float64], str]:
    attention = getattr(policy, "last_attention", None)
    n = len(observation["crops"])
    if attention is not None and action < attention.shape[0]:
        return np.asarray(attention[action][:n], dtype=np.float64), "cross-attention of the chosen grasp"
    if hasattr(policy, "box_scores"):
        scores = np.asarray(policy.box_scores(observation), dtype=np.float64)
        if scores.size:
            e = np.exp(scores - scores.max())
            return e / e.sum(), "box-instruction similarity (softmax)"
    return np.zeros(n), "weight"


class _Recorder:
    """Wraps the policy so the project's one episode loop drives the video: a frame when the episode
    starts (``reset``), when a grasp is chosen (``act``), during the grasp (the env's phase hook) and after
    it (the loop's ``on_step``)."""

    def __init__(self, env: Any, policy: Any, progress: Callable[[str], None] | None) -> None:
        self.base = env.unwrapped
        self.policy = policy
        self.progress = progress
        self.camera = demo_camera()
        self.frames: list[NDArray[np.uint8]] = []
        self.instruction = ""
        self.status = ""
        self.attempts = 0
        self.view: StepView | None = None  # set at reset, when there is a top-down render

    def _plain_view(self) -> StepView:
        return StepView(self.base.top_view, self.base.box_pixels, np.zeros(0), None)

    def frame(self, status: str) -> None:
        assert self.view is not None, "frames start at reset"
        scene = cam.render(self.camera, self.base.sim).rgb.copy()
        self.frames.append(compose(scene, self.view, self.instruction, status))

    def reset(self, seed: int | None = None) -> None:
        self.policy.reset(seed)
        self.instruction = self.base.instruction
        self.view = self._plain_view()
        self.frame(f"targets: {', '.join(self.base.target_names) or '-'}")

    def act(self, observation: dict[str, Any], action_mask: NDArray[np.bool_]) -> int:
        action = int(self.policy.act(observation, action_mask))
        weights, label = _box_weights(self.policy, observation, action)
        g = self.base.grasp_set
        jaws = grasp_jaw_pixels(
            self.base.top_camera, g.positions[action], g.quaternions[action], g.widths[action]
        )
        self.view = StepView(self.base.top_view, self.base.box_pixels, weights, jaws, weights_label=label)
        self.attempts += 1
        self.status = f"attempt {self.attempts}: grasp {action} of {int(action_mask.sum())}"
        self.frame(self.status + " - chosen")
        return action

    def on_phase(self, name: str) -> None:
        self.frame(f"{self.status} - {name}")

    def on_step(self, action: int, info: dict[str, Any]) -> None:
        del action
        result = f"lifted {info['grasped']}" if info.get("grasped") else "nothing lifted"
        status = f"attempt {self.attempts}: {result} ({info.get('outcome', '')})"
        if self.progress is not None:
            self.progress(status)
        self.view = self._plain_view()
        self.frame(status)


def record_episode(
    env: Any,
    policy: Any,
    seed: int,
    options: dict[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[NDArray[np.uint8]], dict[str, Any]]:
    """Run one episode (through :func:`vlgrasp_agents.evaluation.run_episode`) and return its frames and
    a summary (instruction, targets, grasps, success)."""
    from vlgrasp_agents.evaluation import run_episode

    recorder = _Recorder(env, policy, progress)
    recorder.base.phase_hook = recorder.on_phase
    try:
        episode = run_episode(env, recorder, seed, options, on_step=recorder.on_step)
    finally:
        recorder.base.phase_hook = None
    final = "SUCCESS" if episode.success else "no target within the budget"
    recorder.frame(f"{final}: {episode.grasps} grasp(s)")
    summary = {
        "instruction": episode.instruction,
        "targets": list(episode.targets),
        "grasped": list(episode.grasped),
        "success": episode.success,
        "motions": episode.grasps,
    }
    return recorder.frames, summary


def write_videos(
    frames: list[NDArray[np.uint8]], out_dir: str | os.PathLike[str], fps: float = 2.0
) -> dict[str, str]:
    """``episode.gif`` and ``episode.mp4`` in ``out_dir`` (each written atomically); returns their paths."""
    import imageio.v2 as imageio

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, str] = {}
    gif = out / "episode.gif"
    from PIL import Image

    # Pillow writes each frame whole (no inter-frame difference): with differences, thin caption text of
    # an earlier frame showed through in later ones
    images = [Image.fromarray(f).quantize(colors=255, method=Image.Quantize.MEDIANCUT) for f in frames]
    with atomic_path(gif, suffix=".gif") as temp:
        images[0].save(
            temp,
            save_all=True,
            append_images=images[1:],
            duration=int(1000 / fps),
            loop=0,
            optimize=False,
            disposal=1,
        )
    paths["gif"] = str(gif)
    mp4 = out / "episode.mp4"
    try:
        with atomic_path(mp4, suffix=".mp4") as temp:
            writer = imageio.get_writer(temp, fps=fps, codec="libx264", macro_block_size=16, quality=7)
            for frame in frames:
                writer.append_data(frame)
            writer.close()
        paths["mp4"] = str(mp4)
    except (ImportError, RuntimeError, OSError) as error:  # no ffmpeg backend: the GIF still stands
        paths["mp4_error"] = f"MP4 not written ({error}); pip install imageio-ffmpeg"
    return paths


def run_demo(
    policy: Any,
    out_dir: str | os.PathLike[str],
    seed: int = 0,
    case: str | os.PathLike[str] | None = None,
    instruction: str | None = None,
    split: str = "seen",
    stage: int = 2,
) -> dict[str, Any]:
    """One recorded episode on a test arrangement (``case``) or a random scene (with ``instruction``)."""
    import gymnasium as gym

    import vlgrasp_env  # noqa: F401  (registers the envs)

    env = gym.make("VLGraspClutter-v0", split=split)
    options: dict[str, Any] = {"test_case": case} if case is not None else {"stage": stage}
    if instruction is not None:
        options["instruction"] = instruction
    start = time.perf_counter()
    try:
        frames, summary = record_episode(env, policy, seed, options, progress=print)
    finally:
        env.close()
    summary["seconds"] = round(time.perf_counter() - start, 2)
    summary["frames"] = len(frames)
    summary["frame_size"] = list(frames[0].shape[:2]) if frames else []
    summary.update(write_videos(frames, out_dir))
    return summary
