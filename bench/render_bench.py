"""Video rendering on the CPU: 10 s of the runout scenario (40 km/h) at 640x480, 30 fps, to an
MP4, with the physics and the rendering shares separated (goal: under 60 s in all).

Shares: physics (the coupled steps between frames), scene (pose copy, kinematics, scene
update, force arrows), GL (mjr_render and reading the pixels; EGL or OSMesa on llvmpipe),
overlay (text), encode (H.264 through imageio-ffmpeg), set-up (terrain-region pre-run, models,
GL context). A rough-road run is timed too (its heightfield tiles cost GL time).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

TITLE = "video rendering: 10 s at 640x480, 30 fps (MP4), physics vs rendering"
DURATION = 10.0  # s simulated
CASES = ("runout", "rough-road")


def run() -> None:
    """Print the wall time per share for each case."""
    from sims.scenario import load_scenario
    from sims.viz.gl import gl_backend
    from sims.viz.renderer import RenderOptions
    from sims.viz.scenario_video import render_scenario

    backend = gl_backend()
    options = RenderOptions(width=640, height=480, fps=30.0)
    print(f"OpenGL backend {backend}; {DURATION:g} s simulated, {options.width}x{options.height}")
    header = ("case", "frames", "total s", "physics", "scene", "GL", "overlay", "encode", "set-up")
    print("  ".join(f"{h:>10}" for h in header))
    with tempfile.TemporaryDirectory() as folder:
        for name in CASES:
            scenario = load_scenario(name, [f"duration_s={DURATION}"])
            start = time.perf_counter()
            times = render_scenario(scenario, Path(folder) / f"{name}.mp4", options, progress=None)
            total = time.perf_counter() - start
            setup = total - times.physics - times.rendering
            row = (times.physics, times.scene, times.gl, times.overlay, times.encode, setup)
            print(
                f"{name:>10}  {times.frames:>10}  {total:>10.1f}  "
                + "  ".join(f"{v:>10.2f}" for v in row)
            )
            per_frame = 1e3 * times.rendering / max(times.frames, 1)
            print(
                f"{'':>10}  physics {100 * times.physics / total:.0f} %, rendering "
                f"{100 * times.rendering / total:.0f} % ({per_frame:.1f} ms/frame), "
                f"set-up {100 * setup / total:.0f} %"
            )
