"""taskcentric: task-centric optimization for assistive mobile manipulators.

Conventions used everywhere in the package:

* Units are SI: metres, radians, seconds (names ending in ``_deg`` are degrees).
* Quaternions are ``(x, y, z, w)`` (scalar last, as scipy and the reference
  task tables). MuJoCo's ``(w, x, y, z)`` is converted at the boundary only.
* A transform named ``a_T_b`` maps coordinates in frame ``b`` into frame ``a``
  and is a ``(4, 4)`` homogeneous matrix (or ``(..., 4, 4)`` for a batch).
* The world frame has its origin on the floor at the head end of the bed,
  ``x`` along the bed toward the feet, ``z`` up.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("taskcentric")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+local"

__all__ = ["__version__"]
