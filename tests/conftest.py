"""Shared pytest configuration: headless rendering backend for MuJoCo.

MuJoCo reads ``MUJOCO_GL`` when it is first imported, and with ``osmesa`` but no libOSMesa the
import itself fails; so OSMesa is chosen only where the library exists. Elsewhere the variable
stays as the user set it and the rendering tests skip with the reason.
"""

import ctypes.util
import os

if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("OSMesa"):
    os.environ["MUJOCO_GL"] = "osmesa"
