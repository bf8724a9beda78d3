"""Shared pytest configuration: headless rendering backend for MuJoCo."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")
