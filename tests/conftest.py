import os

# Offscreen OpenGL for the render tests (CI installs Mesa's EGL).
os.environ.setdefault("MUJOCO_GL", "egl")
