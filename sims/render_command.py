"""``tractor-sim render SCENARIO --out FILE.mp4`` and ``tractor-sim view SCENARIO``.

``render`` drives the scenario headless and writes an MP4 (H.264) or, for ``FILE.gif``, a GIF:
the terrain the tyres see, the tyre forces as arrows at the contact points (F_x red, F_y green,
F_z blue, 1 m per 20 kN), and a readout of time, speed and seat acceleration. ``--still
FILE.png --still-at-s T`` saves the single frame at T s instead (or as well). OpenGL: EGL, else
OSMesa (see :mod:`sims.render`).

``view`` opens MuJoCo's interactive viewer with the tyre model running in real time (needs a
display).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

from sims.errors import UserError
from sims.run_command import add_scenario_arguments

if TYPE_CHECKING:
    import numpy as np

    from sims.render import FrameTimes, RenderOptions
    from sims.scenario import Scenario


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``render`` and ``view`` commands."""
    parser = subparsers.add_parser(
        "render",
        help="render a scenario to an MP4 (or GIF) video, headless",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_arguments(parser)
    parser.add_argument("--out", type=Path, default=None, help="video file, .mp4 or .gif")
    parser.add_argument("--width", type=int, default=640, help="pixels (even; default 640)")
    parser.add_argument("--height", type=int, default=480, help="pixels (even; default 480)")
    parser.add_argument("--fps", type=float, default=30.0, help="frames per second (30)")
    parser.add_argument("--duration-s", type=float, default=None, help="override duration_s")
    parser.add_argument(
        "--camera",
        default="chase",
        choices=("chase", "side", "front", "wheel"),
        help="chase (behind left), side, front, or wheel (close view of --wheel)",
    )
    parser.add_argument("--wheel", default="rl", choices=("fl", "fr", "rl", "rr"))
    parser.add_argument(
        "--slow-motion",
        type=float,
        default=1.0,
        metavar="FACTOR",
        help="video time per simulated time (2: half speed)",
    )
    parser.add_argument("--no-arrows", action="store_true", help="no tyre force arrows")
    parser.add_argument("--no-overlay", action="store_true", help="no text readout")
    parser.add_argument("--shadows", action="store_true", help="shadows (slower on the CPU)")
    parser.add_argument("--still", type=Path, default=None, help="save one frame as PNG")
    parser.add_argument(
        "--still-at-s", type=float, default=None, help="time of the still (s; default: the end)"
    )
    parser.set_defaults(func=run)

    view = subparsers.add_parser(
        "view",
        help="watch a scenario in MuJoCo's interactive viewer (needs a display)",
        description="Open MuJoCo's passive viewer with the tyre model running in real time.",
    )
    add_scenario_arguments(view)
    view.add_argument("--duration-s", type=float, default=None, help="override duration_s")
    view.add_argument("--no-arrows", action="store_true", help="no tyre force arrows")
    view.set_defaults(func=view_command)


def _options(args: argparse.Namespace) -> RenderOptions:
    from sims.render import RenderOptions

    options = RenderOptions(
        width=args.width,
        height=args.height,
        fps=args.fps,
        camera=args.camera,
        wheel=args.wheel,
        slow_motion=args.slow_motion,
        arrows=not args.no_arrows,
        overlay=not args.no_overlay,
        shadows=args.shadows,
    )
    options.check()
    return options


def _scenario(args: argparse.Namespace) -> Scenario:
    from sims.scenario import load_scenario

    overrides = list(args.overrides)
    if args.duration_s is not None:
        overrides.append(f"duration_s={args.duration_s}")
    return load_scenario(args.scenario, overrides)


def run(args: argparse.Namespace) -> int:
    """The ``render`` command."""
    from sims.render import gl_backend

    if args.out is None and args.still is None:
        raise UserError("render: give --out FILE.mp4 (or .gif) and/or --still FILE.png")
    for path, suffixes in ((args.out, (".mp4", ".gif")), (args.still, (".png",))):
        if path is not None and path.suffix.lower() not in suffixes:
            raise UserError(f"{path}: the file name must end in {' or '.join(suffixes)}")
    gl_backend()  # before MuJoCo is imported: it reads MUJOCO_GL once
    options = _options(args)
    scenario = _scenario(args)
    times = render_scenario(scenario, args.out, options, still=args.still, still_at=args.still_at_s)
    if args.out is not None:
        print(
            f"{scenario.name}: {times.frames} frames ({options.width}x{options.height}, "
            f"{options.fps:g} fps) in {times.physics + times.rendering:.1f} s "
            f"(physics {times.physics:.1f} s, rendering {times.rendering:.1f} s) -> {args.out}"
        )
    if args.still is not None:
        print(f"  still -> {args.still}")
    return 0


def drive_extent(scenario: Scenario, duration: float) -> np.ndarray:
    """Chassis (x, y) positions (m) over a quick run of the scenario, for the terrain region."""
    import numpy as np

    from sims.simulation import SimulationError

    sim = scenario.build()
    start = sim.position[:2]
    try:
        recording = sim.run(duration, record_every=max(1, int(round(0.1 / sim.dt))))
    except SimulationError as err:
        recording = err.recording
    xy = [start[None, :]]
    if recording is not None and len(recording):
        columns = recording.tractor(0)
        xy.append(np.stack([columns["x"], columns["y"]], axis=1))
    return np.concatenate(xy)


def render_scenario(
    scenario: Scenario,
    path: str | os.PathLike | None,
    options: RenderOptions | None = None,
    still: str | os.PathLike | None = None,
    still_at: float | None = None,
    progress: bool = True,
) -> FrameTimes:
    """Render ``scenario`` to the video ``path`` (.mp4/.gif) and/or one PNG ``still`` at
    ``still_at`` s (default: the last frame); returns the wall times per share."""
    from sims.progress import Progress
    from sims.render import RenderOptions, TractorRenderer, VideoWriter, drive_region, frames

    options = options or RenderOptions()
    options.check()
    duration = scenario.duration
    region = drive_region(drive_extent(scenario, duration))
    sim = scenario.build()
    frame_dt = 1.0 / (options.fps * options.slow_motion)
    still_frame = None
    if still is not None:
        still_at = duration - frame_dt if still_at is None else still_at
        if not 0.0 <= still_at <= duration:
            raise UserError(f"--still-at-s {still_at:g}: allowed 0 to {duration:g} s")
        still_frame = int(round(still_at / frame_dt))
    with TractorRenderer(sim, *region, options) as renderer:
        if path is None:  # the still alone: no frames in between
            sim.step(int(round(still_frame * frame_dt / sim.dt)))
            _save_png(renderer.render(), still)
            return renderer.times
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        bar = Progress(f"render {scenario.name}", unit="s simulated") if progress else None
        writer = VideoWriter(path, options.fps, (options.width, options.height))
        try:
            for k, frame in enumerate(frames(renderer, duration, bar)):
                start = time.perf_counter()
                writer.write(frame)
                if k == still_frame:
                    _save_png(frame, still)
                renderer.times.encode += time.perf_counter() - start
            start = time.perf_counter()
        finally:
            writer.close()
            if bar is not None:
                bar.close()
        renderer.times.encode += time.perf_counter() - start
        return renderer.times


def _save_png(frame: np.ndarray, path: str | os.PathLike) -> None:
    import imageio.v3 as iio

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, frame)


# ------------------------------------------------------------------------------------- viewer
def _has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view_command(args: argparse.Namespace) -> int:
    """The ``view`` command: the passive viewer, stepping the simulation in real time."""
    if not _has_display():
        raise UserError(
            "view needs a display (DISPLAY / WAYLAND_DISPLAY is not set); on a headless machine "
            "use `tractor-sim render SCENARIO --out run.mp4`"
        )
    os.environ.setdefault("MUJOCO_GL", "glfw")
    import mujoco
    import mujoco.viewer

    from sims.render import RenderOptions, TractorRenderer, render_model

    scenario = _scenario(args)
    region = drive_region_for(scenario)
    sim = scenario.build()
    model, tiles = render_model(sim.terrain, *region, 1280, 720)
    data = mujoco.MjData(model)
    # The arrows reuse the renderer's scene code without its GL context.
    arrows = TractorRenderer.__new__(TractorRenderer)
    arrows.sim, arrows.model, arrows.data = sim, model, data
    arrows.options = RenderOptions(arrows=not args.no_arrows)
    from sims.vehicle_model import tractor_index

    arrows._index = tractor_index(model)
    arrows._half_widths = model.geom_size[arrows._index.tyre_geom_ids, 1].copy()
    try:
        handle = mujoco.viewer.launch_passive(model, data)
    except Exception as err:  # GLFW reports a missing display in several ways
        raise UserError(f"cannot open the viewer: {err}") from None
    frame_dt = 1.0 / 60.0
    with handle as viewer:
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        viewer.cam.trackbodyid = model.body("chassis").id
        viewer.cam.distance, viewer.cam.azimuth, viewer.cam.elevation = 13.0, 28.0, -18.0
        wall0 = time.perf_counter()
        while viewer.is_running() and sim.time < scenario.duration:
            target = time.perf_counter() - wall0
            steps = int((target - sim.time) / sim.dt)
            if steps > 0:
                sim.step(steps)
            with viewer.lock():
                data.qpos[:] = sim.data.qpos
                data.qvel[:] = sim.data.qvel
                data.time = sim.time
                mujoco.mj_fwdPosition(model, data)
                tiles.show_near(model, data.subtree_com[arrows._index.chassis_body, :2])
                viewer.user_scn.ngeom = 0
                if arrows.options.arrows:
                    arrows.scene = viewer.user_scn
                    arrows._add_arrows()
            viewer.sync()
            time.sleep(max(0.0, frame_dt - (time.perf_counter() - wall0 - target)))
        # Let the viewer's thread finish before the interpreter tears GLFW down at exit
        # (otherwise the two race and the process can crash on the way out).
        viewer.close()
    for thread in threading.enumerate():  # MuJoCo's viewer thread ("... (_launch_internal)")
        if thread is not threading.current_thread() and "_launch_internal" in thread.name:
            thread.join(timeout=5.0)
    return 0


def drive_region_for(scenario: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """The ground region (m) the scenario's tractor drives over, with margins."""
    from sims.render import drive_region

    return drive_region(drive_extent(scenario, scenario.duration))


def demo_video(out_root: Path) -> None:
    """Demo step: 6 s of the runout scenario at 40 km/h (the critical speed) as an MP4 and a
    PNG still, 480x360, under ``out_root/video``."""
    from sims.render import RenderOptions
    from sims.scenario import load_scenario

    out = Path(out_root) / "video"
    scenario = load_scenario("runout", ["duration_s=6", "speed_kmh=40"])
    options = RenderOptions(width=480, height=360, fps=30.0)
    video, still = out / "runout.mp4", out / "runout.png"
    times = render_scenario(scenario, video, options, still=still, still_at=4.0)
    print(
        f"  runout at 40 km/h, 5 mm rear runout: {times.frames} frames "
        f"{options.width}x{options.height} (physics {times.physics:.1f} s, rendering "
        f"{times.rendering:.1f} s) -> {video}, still -> {still}"
    )
