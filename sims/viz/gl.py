"""Headless OpenGL for offscreen rendering: which backend, probed once, and a GL context.

``MUJOCO_GL`` if set, else EGL first, then OSMesa, each probed once in a subprocess (a backend
that fails cannot be swapped within one process); neither working is a
:class:`~sims.errors.UserError` naming the Debian packages. Call :func:`gl_backend` before MuJoCo
is first imported: MuJoCo reads ``MUJOCO_GL`` once, at import.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

from sims.errors import UserError

#: Headless backends in the order they are tried, and the Debian packages each needs.
BACKENDS: tuple[str, ...] = ("egl", "osmesa")
GL_PACKAGES: dict[str, str] = {"egl": "libegl1 libgl1 libegl-mesa0", "osmesa": "libosmesa6"}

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


def gl_context(width: int, height: int):
    """A current GLContext (``width`` x ``height`` px) of the chosen backend."""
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
