"""The head camera of the simulated bedside, drawn in a process of its own.

MuJoCo's renderer holds Python's interpreter lock while it draws (tens of
milliseconds in software rendering): drawn in the server's process it would
hold up the control loop and the WebSocket as long. :class:`CameraProcess`
starts ``python -m taskcentric.bedside.web.camera``, hands it the model once,
and per frame sends the scene's state (joint values, mocap poses: a few hundred
bytes) and reads a JPEG back over its standard input and output, so the
drawing runs beside the control loop, on the other core. The child ends when
its input closes (the server stopped or died).

Drawn without shadows, reflections and multisampling (about 10 ms a frame in
software rendering, against 150 ms with them): the page needs the view, not the
look.
"""

import os
import pickle
import struct
import subprocess
import sys
from typing import Any, BinaryIO

import numpy as np

_LEN = struct.Struct("<I")


def _write(f: BinaryIO, data: bytes) -> None:
    f.write(_LEN.pack(len(data)) + data)
    f.flush()


def _read(f: BinaryIO) -> bytes | None:
    head = f.read(_LEN.size)
    if len(head) < _LEN.size:
        return None
    (n,) = _LEN.unpack(head)
    data = f.read(n)
    return data if len(data) == n else None


def _serve(camera: str, width: int, height: int, quality: int) -> int:
    """The child: the model, then ``(qpos, mocap_pos, mocap_quat)`` in, JPEGs out."""
    import io

    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco
    from PIL import Image

    inp, out = sys.stdin.buffer, sys.stdout.buffer
    blob = _read(inp)
    if blob is None:
        return 0
    model = pickle.loads(blob)
    model.vis.quality.offsamples = 0
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height=height, width=width)
    flags = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
             mujoco.mjtRndFlag.mjRND_SKYBOX)
    _write(out, b"ready")
    try:
        while (msg := _read(inp)) is not None and msg:
            data.qpos[:], data.mocap_pos[:], data.mocap_quat[:] = pickle.loads(msg)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera=camera)
            for f in flags:
                renderer.scene.flags[f] = False
            buf = io.BytesIO()
            Image.fromarray(renderer.render()).save(buf, format="JPEG", quality=quality)
            _write(out, buf.getvalue())
    except (BrokenPipeError, KeyboardInterrupt):
        pass
    finally:
        renderer.close()
    return 0


class CameraProcess:
    """The head camera (``camera``, a MuJoCo camera of ``model``) drawn by a child process.

    Args:
        model: the world's ``MjModel`` (copied to the child once).
        camera: the camera's name.
        width, height: the image size [px]; ``quality`` the JPEG quality (1-95).
    """

    def __init__(self, model: Any, camera: str, width: int = 480, height: int = 360,
                 quality: int = 70) -> None:
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "taskcentric.bedside.web.camera", camera, str(width),
             str(height), str(quality)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        _write(self.proc.stdin, pickle.dumps(model))
        self._ready = False

    def draw(self, qpos: np.ndarray, mocap_pos: np.ndarray, mocap_quat: np.ndarray) -> bytes:
        """The JPEG of the scene at these values (blocks until drawn; the interpreter
        lock is free meanwhile)."""
        if not self._ready:
            self._ready = _read(self.proc.stdout) == b"ready"
            if not self._ready:
                raise RuntimeError("the camera process did not start (see its error above)")
        _write(self.proc.stdin, pickle.dumps((qpos, mocap_pos, mocap_quat)))
        jpeg = _read(self.proc.stdout)
        if jpeg is None:
            raise RuntimeError("the camera process ended")
        return jpeg

    def close(self) -> None:
        try:
            _write(self.proc.stdin, b"")
            self.proc.stdin.close()
        except (BrokenPipeError, OSError, ValueError):
            pass
        try:
            self.proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


if __name__ == "__main__":
    cam, w, h, q = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    sys.exit(_serve(cam, w, h, q))
