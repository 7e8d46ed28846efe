"""`hislo-video`: render an episode of a policy to an animated GIF."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np


def _offscreen_gl() -> None:
    """A video needs no window: on a Linux machine without a display, render offscreen with
    EGL unless the user chose a backend (MuJoCo reads MUJOCO_GL when it is first imported)."""
    if (
        sys.platform.startswith("linux")
        and "mujoco" not in sys.modules
        and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    ):
        os.environ.setdefault("MUJOCO_GL", "egl")


_offscreen_gl()  # before anything imports mujoco

from hislo_env.cli.common import actor_from_args, add_policy_arguments  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-video", description=__doc__.splitlines()[0])
    add_policy_arguments(ap)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--steps",
        type=int,
        default=80,
        help="control steps to render (0.1 s each; the automatic swing is one step)",
    )
    ap.add_argument("--out", type=Path, default=Path("episode.gif"))
    ap.add_argument("--width", type=int, default=480)
    args = ap.parse_args(argv)
    from hislo_env.envs import GentleDumpEnv

    # The env itself, without the TimeLimit: --steps alone says how long the video is.
    env = GentleDumpEnv(render_mode="rgb_array")
    try:
        actor = actor_from_args(args)
        if hasattr(actor, "check_limits"):
            actor.check_limits(env.action_limits)
    except ValueError as err:
        env.close()
        print(f"hislo-video: {err}", file=sys.stderr)
        return 2
    from PIL import Image

    from hislo_env.evaluation.rollout import rollout

    frames = []
    try:
        rollout(
            env,
            actor,
            args.seed,
            on_reset=lambda obs, info: frames.append(env.render()),
            on_step=lambda step: frames.append(env.render()),
            max_steps=args.steps,
        )
    finally:
        env.close()
    height = int(round(frames[0].shape[0] * args.width / frames[0].shape[1]))
    images = [Image.fromarray(np.asarray(f)).resize((args.width, height)) for f in frames]
    images[0].save(args.out, save_all=True, append_images=images[1:], duration=100, loop=0, optimize=True)
    print(f"{len(images)} frames ({len(images) / 10:.1f} s at 10 fps) written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
