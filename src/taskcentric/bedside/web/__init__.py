"""The bedside web interface: a page that runs the tasks and teleoperates the robot and
the bed over the same command API as the system itself (``taskcentric bedside serve``).

:mod:`.protocol` (the messages), :mod:`.teleop` (manual controls as system commands),
:mod:`.runner` (the simulated bedside in real time), :mod:`.server` (FastAPI, the
WebSocket, security), ``static/`` (the page: HTML, CSS and JavaScript, no build step).
FastAPI and uvicorn are the ``web`` extra: ``pip install 'taskcentric[web]'``.
"""

import os as _os

# the head camera renders offscreen: EGL unless the user chose (as taskcentric.models.render)
_os.environ.setdefault("MUJOCO_GL", "egl")
