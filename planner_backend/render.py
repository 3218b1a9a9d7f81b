"""Pictures of a plan: `plan.png` (the whole motion) and `plan.gif` (the motion as it happens).

Colours as in the paper's Fig. 3: fixed bodies red, movable boxes blue, propositional regions
yellow, the robot and its path green. The picture shows every movable box at its start (outline)
and its end (filled), and marks where the robot pushed. Both are drawn by the same scene drawing
(matplotlib, Agg); the animation moves the robot and box artists and keeps at most `MAX_FRAMES`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon as PolygonPatch, Rectangle  # noqa: E402
from PIL import Image  # noqa: E402

from kb.scene import Scene  # noqa: E402

MAX_FRAMES = 120
FIXED, MOVABLE, REGION, ROBOT = "#c0392b", "#2e6fd1", "#f7dc6f", "#27ae60"


def _figure(scene: Scene, title: str):
    """A figure with the workspace, the regions and the fixed bodies (what never moves)."""
    x0, y0, x1, y1 = scene.workspace
    scale = 6.0 / max(x1 - x0, y1 - y0)
    fig, ax = plt.subplots(figsize=((x1 - x0) * scale + 0.6, (y1 - y0) * scale + 0.9), dpi=100)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="black", linewidth=2))
    for region in scene.regions:
        ax.add_patch(PolygonPatch(region.polygon, closed=True, facecolor=REGION, edgecolor="#b7950b"))
        cx, cy = region.shape.centroid.coords[0]
        ax.text(cx, cy, region.name, ha="center", va="center", fontsize=9, weight="bold")
    for body in scene.bodies:
        if not body.movable:
            ax.add_patch(PolygonPatch(body.box.corners(), closed=True, facecolor=FIXED,
                                      edgecolor=FIXED))
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig, ax


def _robot_patch(scene: Scene, xy) -> Circle:
    radius = max(scene.robot.radius, 0.05 * (scene.workspace[2] - scene.workspace[0]) / 10)
    return Circle(xy, radius, facecolor=ROBOT, edgecolor="#145a32", zorder=5)


def render_picture(scene: Scene, robot_xy: np.ndarray, body_poses: np.ndarray, pushing: np.ndarray,
                   title: str, path: str | Path) -> Path:
    """plan.png: `robot_xy` (n, 2) reference points, `body_poses` (n, k, 3) poses of the movable
    bodies (scene order), `pushing` (n,) whether a body moved in the step reaching that point."""
    fig, ax = _figure(scene, title)
    movable = scene.movable_bodies
    for k, body in enumerate(movable):
        start, end = body_poses[0, k], body_poses[-1, k]
        ax.add_patch(PolygonPatch(body.box.corners(start), closed=True, fill=False, edgecolor=MOVABLE,
                                  linestyle="--", linewidth=1.2))
        ax.add_patch(PolygonPatch(body.box.corners(end), closed=True, facecolor=MOVABLE, alpha=0.85,
                                  edgecolor="#1b4f72"))
        ax.text(end[0], end[1], body.name, ha="center", va="center", fontsize=7, color="white")
    ax.plot(robot_xy[:, 0], robot_xy[:, 1], color=ROBOT, linewidth=1.5, zorder=4)
    if pushing.any():
        ax.scatter(robot_xy[pushing, 0], robot_xy[pushing, 1], s=10, color="#8e44ad", zorder=6,
                   label="pushing")
        ax.legend(loc="best", fontsize=7, framealpha=0.6)
    ax.add_patch(_robot_patch(scene, robot_xy[-1]))
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def render_animation(scene: Scene, robot_xy: np.ndarray, body_poses: np.ndarray, title: str,
                     path: str | Path, frame_seconds: float) -> Path:
    """plan.gif: the robot and the boxes moving; `frame_seconds` is the time between two states.
    The still scene is drawn once; each frame redraws only the moving artists on it (blitting)."""
    n = len(robot_xy)
    frames_at = np.unique(np.linspace(0, n - 1, min(n, MAX_FRAMES)).round().astype(int))
    fig, ax = _figure(scene, title)
    movable = scene.movable_bodies
    boxes = [ax.add_patch(PolygonPatch(b.box.corners(body_poses[0, k]), closed=True, facecolor=MOVABLE,
                                       edgecolor="#1b4f72", alpha=0.85, animated=True))
             for k, b in enumerate(movable)]
    trail, = ax.plot([], [], color=ROBOT, linewidth=1.2, zorder=4, animated=True)
    robot = ax.add_patch(_robot_patch(scene, robot_xy[0]))
    robot.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images: list[Image.Image] = []
    for i in frames_at:
        canvas.restore_region(background)
        for k, (body, patch) in enumerate(zip(movable, boxes)):
            patch.set_xy(body.box.corners(body_poses[i, k]))
            ax.draw_artist(patch)
        trail.set_data(robot_xy[: i + 1, 0], robot_xy[: i + 1, 1])
        ax.draw_artist(trail)
        robot.center = tuple(robot_xy[i])
        ax.draw_artist(robot)
        frame = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        images.append(frame.quantize(colors=64) if not images else frame.quantize(palette=images[0], dither=Image.Dither.NONE))
    plt.close(fig)
    step = (frames_at[1] - frames_at[0]) if len(frames_at) > 1 else 1
    duration_ms = min(150, max(40, int(1000 * frame_seconds * step)))  # real time, at most ~18 s
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration_ms, loop=0)
    return path


def plan_title(formula: str, simplified: str | None, seconds: float, solved: bool) -> str:
    """φ, ψ when it differs, and the planning time."""
    text = f"φ = {formula}"
    if simplified is not None and simplified != formula:
        text += f"\nψ = {simplified}"
    return text + f"\n{'solved' if solved else 'not solved'} in {seconds:.2f} s"


def draw(scene: Scene, robot_xy: Sequence, body_poses: np.ndarray, pushing: np.ndarray, title: str,
         out_dir: Path, frame_seconds: float) -> tuple[Path, Path]:
    """Both pictures into `out_dir`: (plan.png, plan.gif)."""
    robot_xy = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    picture = render_picture(scene, robot_xy, body_poses, pushing, title, out_dir / "plan.png")
    animation = render_animation(scene, robot_xy, body_poses, title, out_dir / "plan.gif", frame_seconds)
    return picture, animation
