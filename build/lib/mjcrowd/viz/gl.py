"""Off-screen OpenGL for MuJoCo: the backend comes from ``MUJOCO_GL``, as in dm_control.

``MUJOCO_GL`` names it: ``egl`` (headless: Mesa's llvmpipe on a CPU machine,
the GPU on an NVIDIA one, picked with ``MUJOCO_EGL_DEVICE_ID``), ``osmesa``
(software) or ``glfw`` (a desktop with a display). When it is unset,
``select()`` takes the first of ``BACKENDS`` whose library is installed (a
library look-up, no context is opened to find out) and exports it as
``MUJOCO_GL``, so MuJoCo, dm_control and child processes imported after that
use the same one. ``check_rendering()`` renders a tiny frame and, when that
fails, raises a ``RuntimeError`` naming the backend and what to install or set.

``Canvas`` makes the GL context itself, from the backend's ``GLContext``
class, instead of leaving it to ``mujoco.Renderer``, which takes the backend
``mujoco`` was first imported with: rendering then works whatever was imported
first (a test suite, a user's script). What cannot be undone within a process
is PyOpenGL's platform: it is bound by the first backend that loads.
"""

from __future__ import annotations

import ctypes.util
import os

import numpy as np

BACKENDS = ("egl", "osmesa")  # tried in this order when MUJOCO_GL is unset
KNOWN = BACKENDS + ("glfw",)
_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
APT_PACKAGES = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 libgbm1",
    "osmesa": "libosmesa6",
}

_selected: str | None = None
_how = ""  # who chose it and how, for messages
_verified = False


def install_hint() -> str:
    return (
        f"For EGL: `apt-get install {APT_PACKAGES['egl']}` and MUJOCO_GL=egl; "
        f"for OSMesa: `apt-get install {APT_PACKAGES['osmesa']}` and MUJOCO_GL=osmesa."
    )


def select() -> str:
    """The backend's name; sets ``MUJOCO_GL`` when it was unset. Idempotent.

    A user-set ``MUJOCO_GL`` is kept; one that is not in ``KNOWN`` raises a
    RuntimeError (before MuJoCo's own, terser error at import).
    """
    global _selected, _how
    if _selected is not None:
        return _selected
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        if user not in KNOWN:
            raise RuntimeError(
                f"MUJOCO_GL={os.environ['MUJOCO_GL']!r} is not a GL backend mjcrowd can render with: "
                f"use {', '.join(KNOWN)}, or unset it and mjcrowd picks egl or osmesa. " + install_hint()
            )
        _selected, _how = user, f"MUJOCO_GL={user} (set by the user)"
        return user
    found = {name: ctypes.util.find_library(_LIBRARIES[name]) for name in BACKENDS}
    _selected = next((name for name in BACKENDS if found[name]), None)
    looked = ", ".join(f"lib{_LIBRARIES[n]} {'found' if found[n] else 'not found'}" for n in BACKENDS)
    if _selected is None:
        # Left unset: with MUJOCO_GL naming a backend whose library is missing,
        # `import mujoco` itself fails, and the physics with it.
        _selected, _how = BACKENDS[0], f"{BACKENDS[0]} (MUJOCO_GL unset; {looked})"
    else:
        _how = f"MUJOCO_GL={_selected} (chosen by mjcrowd: {looked})"
        os.environ["MUJOCO_GL"] = _selected
    return _selected


def describe() -> str:
    """One line: the backend and who chose it."""
    select()
    return _how


def _context_class(name: str):
    if name == "egl":
        from mujoco.egl import GLContext
    elif name == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.glfw import GLContext
    return GLContext


def _failure(error: BaseException) -> str:
    others = [name for name in BACKENDS if name != _selected]
    return (
        f"MuJoCo off-screen rendering does not work with {_how}: {type(error).__name__}: {error}\n"
        f"Install that backend's libraries, or set MUJOCO_GL to another one "
        f"({', '.join(others)}) before running. " + install_hint()
    )


class Canvas:
    """An off-screen frame of ``width`` × ``height`` for one model: draws a
    ``mujoco.MjvScene`` and returns it as (height, width, 3) uint8 RGB.

    MuJoCo reads the model's ``vis.quality`` (multisampling, mesh facets) when
    the canvas is made; its off-screen buffer is enlarged to fit the frame for
    that moment only. Always ``close()``: it frees the GL context.
    """

    def __init__(self, model, width: int, height: int) -> None:
        import mujoco

        self._gl = self._context = None
        name = select()
        try:
            self._gl = _context_class(name)(width, height)
            self._gl.make_current()
            frame = model.vis.global_
            saved = frame.offwidth, frame.offheight
            frame.offwidth, frame.offheight = max(saved[0], width), max(saved[1], height)
            try:
                self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
            finally:
                frame.offwidth, frame.offheight = saved
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        except Exception as error:  # noqa: BLE001 - any failure means no rendering
            self.close()
            raise RuntimeError(_failure(error)) from error
        self.backend = name
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, scene) -> np.ndarray:
        import mujoco

        if self._context is None:
            raise RuntimeError("the canvas is closed")
        self._gl.make_current()
        mujoco.mjr_render(self._rect, scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._context)
        return np.flipud(self._rgb).copy()  # GL's rows run bottom-up

    def renderer_name(self) -> str:
        """GL_RENDERER, e.g. 'llvmpipe (LLVM 15.0.6, 256 bits)' (informative only)."""
        try:
            from OpenGL import GL

            self._gl.make_current()
            return GL.glGetString(GL.GL_RENDERER).decode()
        except Exception:  # noqa: BLE001
            return "unknown"

    def close(self) -> None:
        if self._context is not None:
            self._gl.make_current()
            self._context.free()
            self._context = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


_TINY_XML = """
<mujoco>
  <worldbody>
    <light pos="0 0 2"/>
    <geom type="sphere" size="0.5" rgba="1 0 0 1"/>
    <camera name="eye" pos="0 0 3"/>
  </worldbody>
</mujoco>
"""


def check_rendering() -> str:
    """Render a 32 × 32 frame; return the backend's name, or raise a
    RuntimeError naming it and what to install or set. Cached once it works."""
    global _verified
    name = select()
    if _verified:
        return name
    try:  # with MUJOCO_GL naming a backend that cannot load, importing mujoco fails
        import mujoco
    except Exception as error:  # noqa: BLE001
        raise RuntimeError(_failure(error)) from error

    model = mujoco.MjModel.from_xml_string(_TINY_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    scene, camera = mujoco.MjvScene(model, maxgeom=10), mujoco.MjvCamera()
    camera.type, camera.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, 0
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
    canvas = Canvas(model, 32, 32)
    try:
        image = canvas.render(scene)
    finally:
        canvas.close()
    if not image.any():
        raise RuntimeError(_failure(RuntimeError("the test frame came back black")))
    _verified = True
    return name
