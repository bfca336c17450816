"""``workbench animate``: the report's run player as a GIF or MP4 for slides, drawn with matplotlib
from a run folder's ``steps.csv`` (a ``workbench run`` folder or a report folder).

Each frame shows what the page's player shows at that time: every chosen controller's robot to
scale at (x, y, θ) — body D × D, wheels 2κ long at ±D/2 — its trail, its error vector to the
reference point, the reference path dashed with its cusps marked, and v and ω commanded (thin)
and applied (thick) of the first controller against ±S_max and ±Ω_max with the time cursor.
Frame k shows the last sample at or before t_0 + k · speed / fps. GIFs are written with Pillow,
MP4 (H.264) with imageio's ffmpeg; the file is written atomically.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from workbench.errors import InputError, Problem, unknown_name

FORMATS = (".gif", ".mp4")
#: Most frames a movie may have (a 30 s run at 20 frames per second is 600).
MAX_FRAMES = 5000


def frame_rows(t: np.ndarray, fps: float, speed: float) -> list[int]:
    """Row of the sample each frame shows: the last sample at or before t_0 + k · speed / fps.

    Examples
    --------
    >>> frame_rows(np.arange(0.0, 1.01, 0.1), fps=5, speed=1.0)
    [0, 2, 4, 6, 8, 10]
    """
    times = np.arange(t[0], t[-1] + 1e-9, speed / fps)
    return [int(i) for i in np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)]


def load_runs(run_dir: Path, controllers: Sequence[str], scenario: str | None) -> tuple[Any, str]:
    """The steps of the chosen controllers on one scenario of ``run_dir``, checked (located errors)."""
    from workbench.results import load_steps

    if not (run_dir / "steps.csv").is_file():
        raise InputError(Problem("argument RUN_DIR", "", f"'{run_dir}' has no steps.csv (give a folder written by "
                                                         "`workbench run` or `workbench report`)"))
    steps = load_steps(run_dir)
    scenarios = list(dict.fromkeys(steps["scenario"].astype(str)))
    if scenario is None:
        scenario = scenarios[0]
    elif scenario not in scenarios:
        raise InputError(Problem("argument --scenario", "", unknown_name("scenario", scenario, scenarios)))
    part = steps[steps["scenario"].astype(str) == scenario]
    have = list(dict.fromkeys(part["controller"].astype(str)))
    problems = [Problem("argument --controller", "", unknown_name("controller", c, have)) for c in controllers if c not in have]
    if problems:
        raise InputError(problems)
    chosen = list(controllers) or have
    return part[part["controller"].astype(str).isin(chosen)], scenario


def _robot_from(run_dir: Path, scenario: str) -> Any:
    """The robot of the run (from the manifest's scenario when it can be read, else the default)."""
    import json

    from workbench.robot import RobotParams

    try:
        manifest = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
        for p in manifest.get("inputs", {}):
            if Path(p).suffix == ".toml" and Path(p).is_file():
                from workbench.scenario import load_scenario

                loaded = load_scenario(p)
                if loaded.name == scenario:
                    return loaded.scenario.robot
    except (OSError, ValueError, InputError, AttributeError):
        pass
    return RobotParams()


def animate(run_dir: str | Path, out: str | Path, controllers: Sequence[str] = (), scenario: str | None = None,
            fps: float = 20.0, speed: float = 1.0, progress: Callable[[str], None] | None = None) -> Path:
    """Write the animation of ``run_dir``'s runs to ``out`` (.gif or .mp4); returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import Affine2D

    from workbench.files import check_writable_dir
    from workbench.report.figures import new_figure
    from workbench.report.player import COLOURS

    run_dir, out = Path(run_dir), Path(out)
    if out.suffix.lower() not in FORMATS:
        raise InputError(Problem("argument --out", "", f"'{out.name}': the file must end in .gif or .mp4"))
    if out.is_dir():
        raise InputError(Problem("argument --out", "", f"'{out}' is a folder; name the .gif or .mp4 file to write"))
    if not (fps > 0 and math.isfinite(fps)) or not (speed > 0 and math.isfinite(speed)):
        raise InputError(Problem("arguments", "--fps/--speed", "must be positive numbers"))
    check_writable_dir(out.parent, "argument --out")
    steps, scenario = load_runs(run_dir, controllers, scenario)
    robot = _robot_from(run_dir, scenario)
    labels = list(dict.fromkeys(steps["controller"].astype(str)))
    runs = {lab: steps[steps["controller"].astype(str) == lab] for lab in labels}
    first = runs[labels[0]]
    t = first["t"].to_numpy(dtype=float)
    rows = frame_rows(t, fps, speed)
    if len(rows) > MAX_FRAMES:
        raise InputError(Problem("arguments", "--fps/--speed", f"{len(rows)} frames are more than {MAX_FRAMES}; "
                                                              "lower --fps or raise --speed"))
    fig = new_figure(12.8, 6.4, left=0.6, right=0.2, bottom=0.6, top=0.5)
    grid = fig.add_gridspec(2, 2, width_ratios=[1.4, 1], wspace=0.25, hspace=0.35)
    world = fig.add_subplot(grid[:, 0])
    axv, axw = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    world.plot(first["x_ref"], first["y_ref"], color="k", lw=0.9, ls=(0, (4, 3)), label="reference")
    from workbench.report.document import cusps

    mid = 0.5 * float(first["x_ref"].min() + first["x_ref"].max())
    for tc in cusps(t, first["v_ref"].to_numpy(dtype=float)):
        k = int(np.argmin(np.abs(t - tc)))
        at = (first["x_ref"].iloc[k], first["y_ref"].iloc[k])
        world.plot(*at, "o", mfc="none", mec="#b00", ms=10)
        right = float(at[0]) > mid       # label toward the middle, so it stays inside the axes
        world.annotate(f"cusp t={tc:.2f} s", at, color="#b00", fontsize=8, xytext=(-6 if right else 6, 6),
                       textcoords="offset points", ha="right" if right else "left")
    xs = np.concatenate([first["x_ref"].to_numpy(float)] + [r["x"].to_numpy(float) for r in runs.values()])
    ys = np.concatenate([first["y_ref"].to_numpy(float)] + [r["y"].to_numpy(float) for r in runs.values()])
    pad = 1.5 * robot.axle_length
    world.set_xlim(xs.min() - pad, xs.max() + pad)
    world.set_ylim(ys.min() - pad, ys.max() + pad)
    world.set_aspect("equal", adjustable="datalim")
    world.set_xlabel("x [m]")
    world.set_ylabel("y [m]")
    world.grid(alpha=0.3)
    D, kappa = robot.axle_length, robot.wheel_radius
    artists = []
    for i, (lab, run) in enumerate(runs.items()):
        colour = COLOURS[i % len(COLOURS)]
        trail, = world.plot([], [], color=colour, lw=1.6, alpha=0.8, label=lab)
        err, = world.plot([], [], color=colour, lw=1.0)
        body = Rectangle((-D / 2, -D / 2), D, D, color=colour, alpha=0.85, zorder=5)
        wheels = [Rectangle((-kappa, side), 2 * kappa, 0.22 * D, color="#222", zorder=6) for side in (D / 2, -D / 2 - 0.22 * D)]
        for patch in (body, *wheels):
            world.add_patch(patch)
        artists.append((run, trail, err, [body, *wheels]))
    ref_dot, = world.plot([], [], "ko", ms=4, zorder=7)
    world.legend(fontsize=8, loc="upper right", framealpha=0.9)
    title = world.set_title("", fontsize=10)
    cursors = []
    for ax, applied, cmd, lim, sym, unit in ((axv, "v", "v_cmd", robot.s_max, "v", "m/s"),
                                             (axw, "omega", "omega_cmd", robot.omega_max, "ω", "rad/s")):
        ax.plot(t, first[applied], lw=2.0, color=COLOURS[0], label="applied (after Eqs. 9–10)")
        ax.plot(t, first[cmd], lw=0.8, color="#222", label="commanded")
        for s in (lim, -lim):
            ax.axhline(s, color="r", ls="--", lw=0.8)
        top = min(max(float(np.nanmax(np.abs(first[applied]))), lim) * 1.15, 3 * lim)
        ax.set_ylim(-max(top, lim * 1.15), max(top, lim * 1.15))
        ax.set_ylabel(f"{sym} [{unit}]")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
        cursors.append(ax.axvline(t[0], color="k", lw=1))
    axv.set_title(f"{labels[0]}: commanded and applied", fontsize=9)
    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(100)
    moving = [a for _, trail, err, patches in artists for a in (trail, err, *patches)] + [ref_dot, title, *cursors]
    for a in moving:
        a.set_animated(True)
    canvas.draw()                                  # the still parts once; each frame redraws only what moves
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for n, k in enumerate(rows):
        for run, trail, err, patches in artists:
            x, y, th = run["x"].to_numpy(float), run["y"].to_numpy(float), run["theta"].to_numpy(float)
            trail.set_data(x[:k + 1], y[:k + 1])
            err.set_data([x[k], run["x_ref"].iloc[k]], [y[k], run["y_ref"].iloc[k]])
            move = Affine2D().rotate(th[k]).translate(x[k], y[k]) + world.transData
            for patch in patches:
                patch.set_transform(move)
        ref_dot.set_data([first["x_ref"].iloc[k]], [first["y_ref"].iloc[k]])
        for c in cursors:
            c.set_xdata([t[k], t[k]])
        title.set_text(f"{scenario}: t = {t[k]:.2f} s ({speed:g}× real time)")
        canvas.restore_region(background)
        for a in moving:
            fig.draw_artist(a)
        frames.append(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())
        if progress and n % 100 == 0:
            progress(f"frame {n + 1}/{len(rows)}")
    _write(out, frames, fps)
    return out


def _write(out: Path, frames: list[np.ndarray], fps: float) -> None:
    """Write ``frames`` as a GIF (Pillow) or an MP4 (imageio's ffmpeg), through a temporary file."""
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    os.close(fd)
    try:
        if out.suffix.lower() == ".gif":
            from PIL import Image

            images = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE, colors=128) for f in frames]
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
        else:
            try:
                import imageio.v2 as imageio
            except ImportError as exc:
                raise InputError(Problem("argument --out", "", "writing .mp4 needs imageio and imageio-ffmpeg "
                                                               "(pip install imageio imageio-ffmpeg); .gif needs only Pillow")) from exc
            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264", quality=7, macro_block_size=16) as w:
                for f in frames:
                    w.append_data(f)  # type: ignore[attr-defined]
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
