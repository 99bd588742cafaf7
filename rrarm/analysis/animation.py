"""An animated GIF of a run of an arm (`rrarm-sim SCENARIO.yaml --animate`): the stick figure
of the chain at each frame (rrarm.analysis.kinematics), the tip's path so far, the desired tip
path, and the simulation time.  A planar arm is drawn in its plane; a spatial one (manifest kind
'spatial') as a 3-D stick figure (mpl_toolkits.mplot3d, a fixed view), the polyline of its joint
and link frame origins (SpatialChain.stick).

Frames: at most MAX_FRAMES (200), played at FPS (20 frames/s): a GIF is a picture of the motion, not
a real-time replay, so its length is bounded (<= 10 s) whatever the horizon; the time stamp on
each frame is the simulation time.  They are spread evenly over the run (the first and the last
sample among them) when that shows the reference's period in FRAMES_PER_PERIOD frames or more;
a longer run would be strobed so (200 frames over 400 s is one frame for every 2 s of a 4 s
sinusoid), and shows instead two windows at that rate, the start and the end of the run
(frame_plan), the tip's path drawn per window.  The legend sits below the axes, off the path.  Drawn on an object-API Figure with the Agg canvas, like the
PNG figures (no backend is selected, nothing is shown), by blitting (see write_animation), and
written by Pillow (a matplotlib dependency) with one palette for all frames: a few ms per frame,
about a second for a full GIF.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis.kinematics import Chain, SpatialChain
from rrarm.analysis.run_robot import plant_parameters, robot_of

MAX_FRAMES = 200
FPS = 20
SIZE_IN, DPI = 4.5, 80          # 360 x 360 px: legible, and small enough to keep a frame ~10 ms


FRAMES_PER_PERIOD = 16


def frame_plan(t, period: float | None, max_frames: int = MAX_FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """(idx, starts): the sample index of every frame, and for every frame the first frame of its
    window (the tip's path is drawn from there).  Evenly spread over the run (frame_indices) when
    that gives the period FRAMES_PER_PERIOD frames; otherwise max_frames / 2 frames at that rate
    from the start and as many up to the end."""
    n = len(t)
    even = frame_indices(n, max_frames)
    if period is None or n < 2 or len(even) < 2:
        return even, np.zeros(len(even), int)
    dt = (float(t[-1]) - float(t[0])) / (n - 1)
    step = max(1, int(period / FRAMES_PER_PERIOD / dt))          # samples between frames
    if (n - 1) / (len(even) - 1) <= step:
        return even, np.zeros(len(even), int)
    half = max_frames // 2
    idx = np.concatenate([np.arange(half) * step, (n - 1) - np.arange(half)[::-1] * step])
    return idx, np.repeat([0, half], half)


def _windows_text(t, idx, starts) -> str:
    """'t = a-b s' of each window of the frames."""
    parts = [(t[idx[k]], t[idx[(np.flatnonzero(starts == k)[-1])]]) for k in np.unique(starts)]
    return "t = " + " and ".join(f"{a:.4g}-{b:.4g} s" for a, b in parts)


def frame_indices(n_samples: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Sample indices of the frames: all samples when there are at most max_frames, otherwise
    max_frames of them evenly spaced, first and last included."""
    if n_samples < 1 or max_frames < 1:
        raise ValueError(f"need at least one sample and one frame, got {n_samples} and {max_frames}")
    if n_samples <= max_frames:
        return np.arange(n_samples)
    return np.unique(np.linspace(0, n_samples - 1, max_frames).round().astype(int))


def chain_of(result, robot) -> Chain:
    """The chain with the plant's true lengths when result.p holds the robot's parameters."""
    P = plant_parameters(result, robot)
    return Chain.of(robot, None if P is None else P[0])


def _desired_tip_path(result, chain: Chain) -> np.ndarray | None:
    """(N, 2): the tip position of the task-space reference x_d when the run has one, else the tip
    path of q_d.  Task coordinates begin with the tip position (x, y; derive/task.py), followed by
    the orientation where there is one (planar3's phi): only the position is drawn."""
    desired = getattr(result, "desired", {}) or {}
    if "x_d" in desired:
        return np.asarray(desired["x_d"], float).reshape(len(result.t), -1)[:, :2]
    if "q_d" in desired:
        return chain.points(desired["q_d"])[1][:, -1]
    return None


def write_animation(result, path, robot=None, max_frames: int = MAX_FRAMES, fps: int = FPS) -> Path:
    """Write the GIF of ``result`` to ``path``; ``robot`` defaults to robot_of(result).
    ValueError when the run has no arm to draw."""
    robot = robot_of(result) if robot is None else robot
    if robot is None:
        raise ValueError(f"run {result.name!r}: plant {result.meta.get('plant')!r} is not an arm; nothing to animate")
    from rrarm.analysis.windows import period_of
    chain = chain_of(result, robot)
    idx, starts = frame_plan(np.asarray(result.t), period_of(result, longest=False), max_frames)
    make = spatial_figure if isinstance(chain, SpatialChain) else planar_figure
    fig, _, render, _ = make(result, robot, chain, idx, starts)
    return _save(fig, render, idx, path, fps)


def planar_figure(result, robot, chain: Chain, idx, starts=None):
    """(fig, canvas, render, artists) of a planar run's stick figure in its plane, as
    spatial_figure; artists["axes"] the axes, artists["legend"] the legend below them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image
    starts = np.zeros(len(idx), int) if starts is None else np.asarray(starts)
    t = np.asarray(result.t)
    origins, tips = chain.points(np.asarray(result.q)[idx])
    desired = _desired_tip_path(result, chain)

    fig = Figure(figsize=(SIZE_IN, SIZE_IN), dpi=DPI)
    # Fixed margins rather than a layout engine: the layout would be re-solved at every frame.
    # The bottom one holds the legend, below the axes: inside, it covered the tip's path.
    fig.subplots_adjust(left=0.15, right=0.97, bottom=0.2, top=0.88)
    ax = fig.subplots()
    ax.set_title(f"{result.name or 'run'} ({robot.name})\n{_windows_text(t, idx, starts)}", fontsize="small")
    _frame_limits(ax, origins, tips, desired)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    if desired is not None:
        ax.plot(desired[:, 0], desired[:, 1], "k--", linewidth=1.0, alpha=0.6, label="desired tip path")
    trace, = ax.plot([], [], color="C1", linewidth=1.2, label="tip path")
    # One line per link and one per prismatic slide (tip of the previous link -> this origin).
    links = [ax.plot([], [], color="C0", linewidth=4, solid_capstyle="round")[0] for _ in range(chain.n)]
    slides = [ax.plot([], [], color="C0", linewidth=1.2, linestyle=":")[0] for _ in range(chain.n)]
    joints, = ax.plot([], [], "o", color="k", markersize=5, zorder=5)
    ax.plot([0.0], [0.0], "s", color="k", markersize=8, zorder=5)           # the base
    stamp = ax.text(0.03, 0.95, "", transform=ax.transAxes, va="top", family="monospace")
    legend = fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=2, fontsize="x-small", frameon=False)

    for artist in (trace, *links, *slides, joints, stamp):
        artist.set_animated(True)         # left out of the background, drawn per frame below
    # Blitting: the axes, ticks, labels and desired path are rendered once and each frame only
    # draws the moving artists over a copy of them.  matplotlib.animation's PillowWriter would
    # re-render the whole figure through savefig at every frame (~50 ms, mostly tick labels),
    # 10 s and more for 200 frames; this is ~5 ms a frame.
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    size = canvas.get_width_height()

    def render(f: int, k: int, upto: int):
        o, tp = origins[f], tips[f]
        prev = np.vstack([[0.0, 0.0], tp[:-1]])                  # where each link's joint sits
        for i in range(chain.n):
            links[i].set_data([o[i, 0], tp[i, 0]], [o[i, 1], tp[i, 1]])
            slides[i].set_data([prev[i, 0], o[i, 0]], [prev[i, 1], o[i, 1]])
        joints.set_data(np.r_[prev[:, 0], tp[-1, 0]], np.r_[prev[:, 1], tp[-1, 1]])
        trace.set_data(tips[starts[f]:upto, -1, 0], tips[starts[f]:upto, -1, 1])
        stamp.set_text(f"t = {t[k]:7.3f} s")
        canvas.restore_region(background)
        for artist in (trace, *links, *slides, joints, stamp):
            ax.draw_artist(artist)
        return Image.frombuffer("RGBA", size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")

    return fig, canvas, render, {"axes": ax, "legend": legend, "trace": trace}


def _save(fig, render, idx, path, fps) -> Path:
    """The GIF of the frames render(f, k, upto) -> RGB image."""
    from PIL import Image
    # One palette for every frame, from a frame with a whole window's tip path drawn (so it holds
    # every colour of the figure): an adaptive palette per frame flickers and costs 10x the time.
    palette = render(len(idx) - 1, idx[-1], len(idx)).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    frames = [render(f, k, f + 1).quantize(palette=palette, dither=Image.Dither.NONE) for f, k in enumerate(idx)]
    path = Path(path)
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=round(1000 / fps),
                   loop=0, optimize=False, disposal=1)
    fig.clear()
    return path


def spatial_figure(result, robot, chain: SpatialChain, idx, starts=None):
    """(fig, canvas, render, artists) of a spatial run's 3-D stick figure: render(f, k, upto) draws
    frame f (sample k, the tip's path from the start of its window, starts[f], up to frame upto)
    and returns the RGB image; artists["chain"] is the Line3D of the polyline SpatialChain.stick,
    artists["joints"] its joint frame origins."""
    starts = np.zeros(len(idx), int) if starts is None else np.asarray(starts)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
    stick = chain.stick(np.asarray(result.q)[idx])                 # (F, 2n + 1, 3)
    desired = getattr(result, "desired", {}) or {}
    x_d = np.asarray(desired["x_d"], float)[:, :3] if "x_d" in desired else None
    if x_d is None and "q_d" in desired and np.isfinite(desired["q_d"]).all():
        x_d = chain.stick(np.asarray(desired["q_d"], float))[:, -1]
    fig = Figure(figsize=(SIZE_IN, SIZE_IN), dpi=DPI)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.1, top=0.9)
    ax = fig.add_subplot(projection="3d")
    t = np.asarray(result.t)
    ax.set_title(f"{result.name or 'run'} ({robot.name})\n{_windows_text(t, idx, starts)}", fontsize="small")
    pts = np.concatenate([stick.reshape(-1, 3)] + ([x_d] if x_d is not None else []))
    center = (pts.min(axis=0) + pts.max(axis=0)) / 2
    half = max(float((pts.max(axis=0) - pts.min(axis=0)).max()) / 2, 0.05) * 1.08
    for axis, c in zip("xyz", center):
        getattr(ax, f"set_{axis}lim")(c - half, c + half)
        getattr(ax, f"set_{axis}label")(f"{axis} (m)")
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=25, azim=-60)
    if x_d is not None:
        ax.plot(x_d[:, 0], x_d[:, 1], x_d[:, 2], "k--", linewidth=1.0, alpha=0.6, label="desired tip path")
    trace, = ax.plot([], [], [], color="C1", linewidth=1.2, label="tip path")
    line, = ax.plot([], [], [], color="C0", linewidth=4, solid_capstyle="round")
    joints, = ax.plot([], [], [], "o", color="k", markersize=4)
    ax.plot([0.0], [0.0], [0.0], "s", color="k", markersize=7)                   # the base
    stamp = ax.text2D(0.03, 0.95, "", transform=ax.transAxes, va="top", family="monospace")
    legend = fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=2, fontsize="x-small", frameon=False)
    moving = (trace, line, joints, stamp)
    for artist in moving:
        artist.set_animated(True)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    size = canvas.get_width_height()

    def render(f: int, k: int, upto: int):
        P = stick[f]
        line.set_data_3d(P[:, 0], P[:, 1], P[:, 2])
        joints.set_data_3d(P[1::2, 0], P[1::2, 1], P[1::2, 2])
        since = starts[f]
        trace.set_data_3d(stick[since:upto, -1, 0], stick[since:upto, -1, 1], stick[since:upto, -1, 2])
        stamp.set_text(f"t = {t[k]:7.3f} s")
        canvas.restore_region(background)
        for artist in moving:
            ax.draw_artist(artist)
        return Image.frombuffer("RGBA", size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")

    return fig, canvas, render, {"chain": line, "joints": joints, "trace": trace, "axes": ax, "legend": legend}


def _frame_limits(ax, origins, tips, desired) -> None:
    """A square view that holds every drawn point (base, joints, tips, desired path), 8 % margin."""
    pts = [np.zeros((1, 2)), origins.reshape(-1, 2), tips.reshape(-1, 2)]
    if desired is not None:
        pts.append(desired)
    pts = np.concatenate(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.05) * 1.08
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)


def write_animations(results: dict, folder, warn: bool = True) -> list[Path]:
    """animation.gif of a single run (LABEL_animation.gif per run of a compare scenario, as the
    figures are named) into folder.  A run without an arm (linear or mass-spring plant) gets one
    warning line on stderr instead (unless warn=False): the other outputs are still worth writing."""
    written = []
    for label, result in results.items():
        robot = robot_of(result)
        if robot is None:
            if warn:
                print(f"warning: --animate: run {label!r} has no arm to draw (plant "
                      f"{result.meta.get('plant')!r}); no animation written", file=sys.stderr)
            continue
        name = "animation.gif" if len(results) == 1 else f"{label}_animation.gif"
        written.append(write_animation(result, Path(folder) / name, robot=robot))
    return written
