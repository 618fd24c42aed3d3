"""Offscreen rendering of tractor runs: headless OpenGL, terrain, force arrows, overlay, frames.

* **OpenGL** (:func:`gl_backend`): ``MUJOCO_GL`` if set, else EGL first, then OSMesa, each
  probed once in a subprocess (a backend that fails cannot be swapped within one process);
  neither working is a :class:`~sims.errors.UserError` naming the Debian packages. This module
  imports MuJoCo only after the choice (``MUJOCO_GL`` is read when MuJoCo is first imported).
* **Scene** (:func:`render_model`): a second MjModel of the same scene and tractor, with a
  visual-only heightfield (``contype = conaffinity = 0``) sampled from the simulation's own
  :class:`~sims.terrain.Terrain` over the region the tractor drives, and the floor plane tilted
  to the terrain's grade below it. Each frame copies the physics ``qpos`` into it; the physics
  model is untouched.
* **Arrows**: the tyre forces F_x (red), F_y (green), F_z (blue) in the wheel ground frame
  (:mod:`sims.coupling`), drawn from each contact point (moved outboard by the tyre's half
  width plus 5 cm so the tyre does not hide them), ``newton_per_m`` (default 20 kN per metre).
* **Overlay**: time, speed and seat acceleration drawn into the frame with Pillow.
* **Frames** (:func:`frames`): one per ``1 / (fps * slow_motion)`` s of simulated time; the
  physics steps in between.
"""

from __future__ import annotations

import importlib
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from sims.errors import UserError

if TYPE_CHECKING:
    import mujoco

    from sims.simulation import Simulation
    from sims.terrain import Terrain

#: Headless backends in the order they are tried, and the Debian packages each needs.
BACKENDS: tuple[str, ...] = ("egl", "osmesa")
GL_PACKAGES: dict[str, str] = {"egl": "libegl1 libgl1 libegl-mesa0", "osmesa": "libosmesa6"}
CAMERAS: tuple[str, ...] = ("chase", "side", "front", "wheel")
NEWTON_PER_M = 20e3  # N per metre of arrow
ARROW_RGBA = {
    "x": (0.9, 0.1, 0.1, 1.0),
    "y": (0.1, 0.8, 0.1, 1.0),
    "z": (0.15, 0.35, 1.0, 1.0),
}

_PROBE = """
import mujoco
ctx = mujoco.GLContext(32, 32)
ctx.make_current()
model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
con.free()
ctx.free()
"""

_backend: str | None = None


def _no_gl_message(detail: str) -> str:
    return (
        f"no usable headless OpenGL for rendering ({detail}). Install EGL "
        f"(Debian/Ubuntu: apt-get install {GL_PACKAGES['egl']}) or OSMesa "
        f"(apt-get install {GL_PACKAGES['osmesa']}), and leave MUJOCO_GL unset or set it to "
        "egl or osmesa"
    )


def probe_backend(backend: str, timeout: float = 120.0) -> str | None:
    """Try ``backend`` in a subprocess: None if it renders, else the reason (one line)."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"{backend}: {err}"
    if done.returncode == 0:
        return None
    lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
    return f"{backend}: {lines[-1] if lines else f'exit code {done.returncode}'}"


def gl_backend(candidates: tuple[str, ...] | None = None) -> str:
    """The headless OpenGL backend of this process (chosen once; see the module doc)."""
    global _backend
    if _backend is not None:
        return _backend
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if candidates is None:
        if requested and requested not in (*BACKENDS, "glfw"):
            raise UserError(_no_gl_message(f"MUJOCO_GL={requested!r} is not egl or osmesa"))
        candidates = (requested,) if requested else BACKENDS
    reasons = []
    for backend in candidates:
        reason = probe_backend(backend)
        if reason is None:
            if "mujoco" not in sys.modules:
                os.environ["MUJOCO_GL"] = backend
            _backend = backend
            return backend
        reasons.append(reason)
    raise UserError(_no_gl_message("; ".join(reasons) or "no backend tried"))


def _gl_context(width: int, height: int):
    """A current GLContext of the chosen backend."""
    backend = gl_backend()
    try:
        if backend == "glfw":
            import mujoco

            context = mujoco.GLContext(width, height)
        else:
            context = importlib.import_module(f"mujoco.{backend}").GLContext(width, height)
        context.make_current()
    except Exception as err:  # the GL libraries' errors have no common base class
        raise UserError(_no_gl_message(f"{backend}: {err}")) from None
    return context


# ------------------------------------------------------------------------------------ scene
def drive_region(
    xy: np.ndarray, margin_back: float = 20.0, margin_front: float = 30.0, margin_side: float = 10.0
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Ground region (m) around chassis positions ``xy[n, 2]``: (x_range, y_range)."""
    x, y = xy[:, 0], xy[:, 1]
    return (
        (float(x.min()) - margin_back, float(x.max()) + margin_front),
        (float(y.min()) - margin_side, float(y.max()) + margin_side),
    )


#: Terrain tiles: side (m); resolution (m) of the near and far version; distances (m) from the
#: tractor up to which each shows (beyond: the floor plane alone).
TILE_SIZE = 8.0
TILE_RESOLUTION = (0.125, 0.5)
TILE_SHOW_M = (14.0, 90.0)
HIDDEN_GROUP = 5  # geom group the renderer does not draw


@dataclass
class TerrainTiles:
    """Heightfield tiles of a render model: geom ids ``[tile, level]`` and tile centres (m)."""

    geom_ids: np.ndarray  # int [n, 2]: near (fine), far (coarse)
    centres: np.ndarray  # [n, 2] (x, y)

    def show_near(self, model: mujoco.MjModel, xy: np.ndarray) -> None:
        """Show the fine tiles close to ``xy``, coarse ones further out, none beyond."""
        if not len(self.centres):
            return
        distance = np.linalg.norm(self.centres - xy, axis=1)
        near = distance < TILE_SHOW_M[0]
        far = ~near & (distance < TILE_SHOW_M[1])
        model.geom_group[self.geom_ids[:, 0]] = np.where(near, 0, HIDDEN_GROUP)
        model.geom_group[self.geom_ids[:, 1]] = np.where(far, 0, HIDDEN_GROUP)


def _add_tile(
    spec: mujoco.MjSpec, name: str, terrain: Terrain, xr: tuple, yr: tuple, resolution: float
) -> None:
    import mujoco

    from sims.terrain import heightfield_grid

    xs, ys, z = heightfield_grid(terrain, xr, yr, resolution)
    z_min, z_max = float(z.min()), float(z.max())
    span = max(z_max - z_min, 1e-4)
    spec.add_hfield(
        name=name,
        nrow=len(ys),
        ncol=len(xs),
        size=[0.5 * (xs[-1] - xs[0]), 0.5 * (ys[-1] - ys[0]), span, 0.02],
        userdata=((z - z_min) / span).astype(np.float32).ravel().tolist(),
    )
    spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=name,
        pos=[0.5 * (xs[0] + xs[-1]), 0.5 * (ys[0] + ys[-1]), z_min],
        material="terrain",
        contype=0,
        conaffinity=0,
        group=HIDDEN_GROUP,
    )


def render_model(
    terrain: Terrain,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    width: int,
    height: int,
) -> tuple[mujoco.MjModel, TerrainTiles]:
    """The scene with one tractor and ``terrain`` over the region as visual heightfield tiles
    (only where the terrain's grid is not zero) above the floor plane of its grade."""
    import mujoco

    from sims.vehicle_model import SCENE_XML

    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.add_material(
        name="terrain",
        textures=["", "groundplane"],
        texrepeat=[TILE_SIZE / 2.0, TILE_SIZE / 2.0],
        reflectance=0.0,
    )
    nx = max(1, math.ceil((x_range[1] - x_range[0]) / TILE_SIZE))
    ny = max(1, math.ceil((y_range[1] - y_range[0]) / TILE_SIZE))
    # The grid part of the terrain (without its plane) decides where tiles are needed.
    plane_free = replace_grade(terrain)
    names, centres = [], []
    coarse_step = TILE_RESOLUTION[1]
    sample_x = np.arange(x_range[0], x_range[0] + nx * TILE_SIZE + 1e-9, coarse_step / 2)
    sample_y = np.arange(y_range[0], y_range[0] + ny * TILE_SIZE + 1e-9, coarse_step / 2)
    grid = plane_free.height(sample_x[None, :], sample_y[:, None])
    lowered = float(grid.min()) < -1e-4
    per_tile = int(round(TILE_SIZE / (coarse_step / 2)))
    for i in range(nx):
        for j in range(ny):
            block = grid[
                j * per_tile : (j + 1) * per_tile + 1, i * per_tile : (i + 1) * per_tile + 1
            ]
            if not lowered and float(np.abs(block).max()) < 1e-5:
                continue  # the floor plane is this tile's ground
            xr = (x_range[0] + i * TILE_SIZE, x_range[0] + (i + 1) * TILE_SIZE)
            yr = (y_range[0] + j * TILE_SIZE, y_range[0] + (j + 1) * TILE_SIZE)
            name = f"terrain_{i}_{j}"
            for level, resolution in zip(("near", "far"), TILE_RESOLUTION, strict=True):
                _add_tile(spec, f"{name}_{level}", terrain, xr, yr, resolution)
            names.append(name)
            centres.append((0.5 * sum(xr), 0.5 * sum(yr)))
    # The floor: the terrain's plane, below the lowest point of the grid where it dips.
    floor = spec.geom("floor")
    normal = np.array([-terrain.grade_x, -terrain.grade_y, 1.0])
    normal /= np.linalg.norm(normal)
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, normal)
    floor.quat = quat
    floor.pos = [0.0, 0.0, min(float(grid.min()), 0.0) - 0.003]
    spec.visual.global_.offwidth = max(width, 1920)
    spec.visual.global_.offheight = max(height, 1080)
    spec.visual.quality.offsamples = 0
    model = spec.compile()
    ids = np.array(
        [[model.geom(f"{n}_{level}").id for level in ("near", "far")] for n in names],
        dtype=np.int64,
    ).reshape(-1, 2)
    return model, TerrainTiles(ids, np.array(centres, dtype=float).reshape(-1, 2))


def replace_grade(terrain: Terrain) -> Terrain:
    """``terrain`` without its plane (grade 0): the grid part alone."""
    from dataclasses import replace

    return replace(terrain, grade_x=0.0, grade_y=0.0)


def _camera(
    model: mujoco.MjModel, name: str, wheel: str
) -> tuple[mujoco.MjvCamera, tuple[float, float, float]]:
    """A tracking camera (its body's subtree COM stays centred) and (distance, az, el)."""
    import mujoco

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    if name == "wheel":
        camera.trackbodyid = model.body(f"wheel_{wheel}").id
        left = wheel.endswith("l")
        view = (3.2, -65.0 if left else 65.0, -12.0)
    else:
        camera.trackbodyid = model.body("chassis").id
        view = {
            "chase": (12.0, 40.0, -16.0),
            "side": (12.0, 90.0, -6.0),
            "front": (12.0, -160.0, -12.0),
        }[name]
    camera.distance, camera.azimuth, camera.elevation = view
    return camera, view


@dataclass
class FrameTimes:
    """Wall time (s) spent per share of a render."""

    physics: float = 0.0
    scene: float = 0.0  # state copy, kinematics, scene update, arrows
    gl: float = 0.0  # mjr_render and reading the pixels
    overlay: float = 0.0
    encode: float = 0.0
    frames: int = 0

    @property
    def rendering(self) -> float:
        """Everything but the physics (s)."""
        return self.scene + self.gl + self.overlay + self.encode


@dataclass(frozen=True)
class RenderOptions:
    """Video settings: size (px), frame rate (1/s), camera, slow-motion factor, decorations."""

    width: int = 640
    height: int = 480
    fps: float = 30.0
    camera: str = "chase"
    wheel: str = "rl"
    slow_motion: float = 1.0
    arrows: bool = True
    overlay: bool = True
    newton_per_m: float = NEWTON_PER_M
    shadows: bool = False

    def check(self) -> None:
        """Raise UserError for out-of-range values."""
        from sims.vehicle_model import WHEELS

        for name in ("width", "height"):
            value = getattr(self, name)
            if not 16 <= value <= 3840 or value % 2:
                raise UserError(f"--{name} {value}: must be even, 16 to 3840 pixels")
        if not 1.0 <= self.fps <= 240.0:
            raise UserError(f"--fps {self.fps:g}: allowed 1 to 240 frames per second")
        if not 0.01 <= self.slow_motion <= 100.0:
            raise UserError(f"--slow-motion {self.slow_motion:g}: allowed 0.01 to 100")
        if self.camera not in CAMERAS:
            raise UserError(f"--camera {self.camera}: allowed {', '.join(CAMERAS)}")
        if self.wheel not in WHEELS:
            raise UserError(f"--wheel {self.wheel}: allowed {', '.join(WHEELS)}")


class TractorRenderer:
    """Renders a single-tractor :class:`~sims.simulation.Simulation` offscreen to RGB arrays."""

    def __init__(
        self,
        sim: Simulation,
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        options: RenderOptions = RenderOptions(),
    ) -> None:
        if sim.n_tractors != 1:
            raise UserError("rendering supports one tractor per simulation")
        options.check()
        self.sim = sim
        self.options = options
        self.times = FrameTimes()
        self._context = _gl_context(options.width, options.height)
        import mujoco

        self.model, self.tiles = render_model(
            sim.terrain, x_range, y_range, options.width, options.height
        )
        if self.model.nq != sim.model.nq:
            raise RuntimeError("render model and physics model differ in their joints")
        self.data = mujoco.MjData(self.model)
        self.scene = mujoco.MjvScene(self.model, maxgeom=2000)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[HIDDEN_GROUP] = 0
        self.context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.camera, _ = _camera(self.model, options.camera, options.wheel)
        self.viewport = mujoco.MjrRect(0, 0, options.width, options.height)
        self._rgb = np.zeros((options.height, options.width, 3), dtype=np.uint8)
        self._font = None
        from sims.vehicle_model import tractor_index

        self._index = tractor_index(self.model)
        self._half_widths = self.model.geom_size[self._index.tyre_geom_ids, 1].copy()

    # ------------------------------------------------------------------- one frame
    def update_scene(self) -> None:
        """Copy the physics pose, update the scene and add the force arrows."""
        import mujoco

        m, d = self.model, self.data
        d.qpos[:] = self.sim.data.qpos
        d.qvel[:] = self.sim.data.qvel
        d.time = self.sim.data.time
        mujoco.mj_fwdPosition(m, d)
        self.tiles.show_near(m, d.subtree_com[self._index.chassis_body, :2])
        mujoco.mjv_updateScene(
            m, d, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene
        )
        flags = self.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self.options.shadows)
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        if self.options.arrows:
            self._add_arrows()

    def _add_arrows(self) -> None:
        import mujoco

        from sims import coupling as cp

        sim, scene = self.sim, self.scene
        wo = sim.wheel_out
        for j, body in enumerate(self._index.body_ids):
            point = wo[j, [cp.WO_PX, cp.WO_PY, cp.WO_PZ]]
            force = wo[j, [cp.WO_FX, cp.WO_FY, cp.WO_FZ]]
            if not np.any(force):
                continue
            axle = self.data.xmat[body].reshape(3, 3)[:, 1]
            normal = sim.terrain.normal(point[0], point[1] - sim.lane_y[j])
            e_x = np.cross(axle, normal)
            e_x /= max(np.linalg.norm(e_x), 1e-9)
            e_y = np.cross(normal, e_x)
            side = 1.0 if j % 2 == 0 else -1.0  # left wheels outboard to +e_y
            base = point + e_y * side * (self._half_widths[j] + 0.05) + 0.03 * normal
            for axis, direction, f in zip("xyz", (e_x, e_y, normal), force, strict=True):
                length = f / self.options.newton_per_m
                if abs(length) < 0.02 or scene.ngeom >= scene.maxgeom:
                    continue
                geom = scene.geoms[scene.ngeom]
                mujoco.mjv_initGeom(
                    geom,
                    mujoco.mjtGeom.mjGEOM_ARROW,
                    np.zeros(3),
                    np.zeros(3),
                    np.eye(3).ravel(),
                    np.array(ARROW_RGBA[axis], dtype=np.float32),
                )
                mujoco.mjv_connector(
                    geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.06, base, base + length * direction
                )
                geom.category = mujoco.mjtCatBit.mjCAT_DECOR
                scene.ngeom += 1

    def render(self) -> np.ndarray:
        """The current state as an RGB frame ``[height, width, 3]`` (uint8, a new array)."""
        import mujoco

        start = time.perf_counter()
        self.update_scene()
        mid = time.perf_counter()
        mujoco.mjr_render(self.viewport, self.scene, self.context)
        mujoco.mjr_readPixels(self._rgb, None, self.viewport, self.context)
        frame = self._rgb[::-1].copy()
        end = time.perf_counter()
        if self.options.overlay:
            self._overlay(frame)
        self.times.scene += mid - start
        self.times.gl += end - mid
        self.times.overlay += time.perf_counter() - end
        self.times.frames += 1
        return frame

    def _overlay(self, frame: np.ndarray) -> None:
        from PIL import Image, ImageDraw, ImageFont

        h = frame.shape[0]
        size = max(8, round(h / 28))
        if self._font is None:
            self._font = ImageFont.load_default(size=size)
        sim = self.sim
        acc = sim.seat_acceleration
        lines = [
            (f"t {sim.time:6.2f} s   v {3.6 * sim.speed:5.1f} km/h", (255, 255, 255)),
            (
                f"seat a  x {acc[0]:+5.2f}  y {acc[1]:+5.2f}  z {acc[2]:+5.2f} m/s^2",
                (255, 255, 255),
            ),
        ]
        strip_h = int(size * 1.25 * (len(lines) + (1 if self.options.arrows else 0)) + size * 0.6)
        strip_h = min(strip_h, h)
        strip = (frame[:strip_h] * 0.45).astype(np.uint8)
        image = Image.fromarray(strip)
        draw = ImageDraw.Draw(image)
        y = int(size * 0.3)
        for text, colour in lines:
            draw.text((int(size * 0.5), y), text, fill=colour, font=self._font)
            y += int(size * 1.25)
        if self.options.arrows:
            x = int(size * 0.5)
            scale = f"(1 m = {self.options.newton_per_m / 1e3:g} kN)"
            for text, rgba in (("F_x", "x"), ("F_y", "y"), ("F_z", "z"), (scale, None)):
                colour = (
                    tuple(int(255 * c) for c in ARROW_RGBA[rgba][:3]) if rgba else (255, 255, 255)
                )
                draw.text((x, y), text, fill=colour, font=self._font)
                x += int(draw.textlength(text + "  ", font=self._font))
        frame[:strip_h] = np.asarray(image)

    def close(self) -> None:
        """Free the GL resources."""
        self.context.free()
        self._context.free()

    def __enter__(self) -> TractorRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ------------------------------------------------------------------------------- the frame loop
def frame_count(duration: float, options: RenderOptions) -> int:
    """Number of frames for ``duration`` (s) of simulated time."""
    return max(1, int(round(duration * options.fps * options.slow_motion)))


def frames(
    renderer: TractorRenderer,
    duration: float,
    progress: Callable[[float, float], None] | None = None,
) -> Iterator[np.ndarray]:
    """Step the simulation and yield a frame every ``1 / (fps * slow_motion)`` s simulated.

    Frame ``k`` shows ``t = k / (fps * slow_motion)`` after the start, ``k = 0 .. n - 1``.
    """
    sim, options = renderer.sim, renderer.options
    n = frame_count(duration, options)
    t0 = sim.time
    steps_done = 0
    for k in range(n):
        target = int(round(k / (options.fps * options.slow_motion) / sim.dt))
        if target > steps_done:
            start = time.perf_counter()
            sim.step(target - steps_done)
            renderer.times.physics += time.perf_counter() - start
            steps_done = target
        yield renderer.render()
        if progress is not None:
            progress(sim.time - t0, duration)


# ------------------------------------------------------------------------------------ writers
@dataclass
class VideoWriter:
    """MP4 (H.264, yuv420p, through imageio-ffmpeg) or GIF (Pillow) by the file's suffix."""

    path: os.PathLike | str
    fps: float
    size: tuple[int, int]  # (width, height) px
    _gif: list[np.ndarray] = field(default_factory=list)
    _pipe: object = None

    def __post_init__(self) -> None:
        self.is_gif = str(self.path).lower().endswith(".gif")
        if not self.is_gif:
            import imageio_ffmpeg

            self._pipe = imageio_ffmpeg.write_frames(
                str(self.path),
                self.size,
                fps=self.fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=2,
                quality=None,
                ffmpeg_log_level="error",
                output_params=["-crf", "20", "-preset", "veryfast"],
            )
            self._pipe.send(None)  # start ffmpeg

    def write(self, frame: np.ndarray) -> None:
        """Append one RGB frame."""
        if self.is_gif:
            self._gif.append(frame)
        else:
            self._pipe.send(np.ascontiguousarray(frame))

    def close(self) -> None:
        """Finish the file."""
        if self.is_gif:
            import imageio.v3 as iio

            if self._gif:
                iio.imwrite(self.path, np.stack(self._gif), duration=1000.0 / self.fps, loop=0)
            self._gif.clear()
        elif self._pipe is not None:
            self._pipe.close()
            self._pipe = None
