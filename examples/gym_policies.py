"""The inverse controller and the packaged ELM as policies of ``needlers/NeedleSteering-v0``.

Runs each controller once in the environment and once through ``needlers simulate``
(``needlers.runs.simulate``) on the same path and prints both tip RMSEs: they agree to round-off, since the
environment steps the same simulator with the same targets and the policies command what the closed loop
commands.

    python examples/gym_policies.py                      # default scene, straight to (0, 0, 110) mm
    python examples/gym_policies.py --trajectory curved  # the x sine to (0, 0, 110) mm
    python examples/gym_policies.py --path my_path.csv   # a user path (x, y, z in mm)
    python examples/gym_policies.py --scene small.toml --end-mm 2 1 15 --allow-scene-mismatch

Needs ``pip install 'needlers[gym]'``. Writes the two ``needlers simulate`` run folders under ``--out``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import gymnasium

import needlers.gym
from needlers.runs import load_controller, simulate, trajectory_from_mm
from needlers.simulation import Simulator, read_scene_file


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scene", help="scene TOML file or packaged scene name (default: built-in scene)")
    parser.add_argument("--trajectory", choices=("straight", "curved"), default="straight")
    parser.add_argument("--end-mm", nargs=3, type=float, default=(0.0, 0.0, 110.0), metavar=("X", "Y", "Z"))
    parser.add_argument("--amplitude-mm", type=float, default=10.0)
    parser.add_argument("--axis", choices=("x", "y"), default="x")
    parser.add_argument("--path", type=Path, help="a user path: CSV or Parquet of x, y, z in mm")
    parser.add_argument("--model", type=Path, help="saved ELM (default: the packaged model)")
    parser.add_argument("--allow-scene-mismatch", action="store_true", help="use the ELM on another scene")
    parser.add_argument("--out", type=Path, help="folder for the simulate runs (default: a temporary one)")
    args = parser.parse_args()

    scene_toml = read_scene_file(args.scene) if args.scene else None
    scene_text = Simulator(scene_toml).scene_toml
    if args.path is not None:
        from needlers.paths import read_path

        trajectory = read_path(args.path, scene_toml=scene_text)
    else:
        trajectory = trajectory_from_mm(
            args.trajectory, args.end_mm, amplitude_mm=args.amplitude_mm, axis=args.axis
        )
    out = args.out or Path(tempfile.mkdtemp(prefix="needlers-gym-"))
    env = gymnasium.make(needlers.gym.ENV_ID, scene_toml=scene_toml, paths=[trajectory])
    elm = load_controller(
        "elm",
        args.model,
        scene_text=scene_text,
        scene_label=args.scene,
        allow_scene_mismatch=args.allow_scene_mismatch,
    )
    assert elm != "inverse"
    limit_mm = env.unwrapped.step_limit_mm  # type: ignore[attr-defined]
    policies: dict[str, needlers.gym.Policy] = {
        "inverse": needlers.gym.InversePolicy(env),
        "elm": needlers.gym.ElmPolicy(elm.model, limit_mm),
    }
    print(f"path: {trajectory.kind}, {trajectory.length_m * 1e3:.1f} mm; tip RMSE after puncture (um)")
    print(f"{'controller':<10} {'environment':>12} {'simulate':>12} {'difference':>12}")
    for name, policy in policies.items():
        episode = needlers.gym.run_episode(env, policy, options={"path_index": 0})
        summary = simulate(
            out / name,
            controller=name,
            model_path=args.model,
            trajectory=trajectory,
            scene_toml=scene_toml,
            allow_scene_mismatch=args.allow_scene_mismatch,
            overwrite=True,
        )
        reference = summary.tip_rmse_um if summary.tip_rmse_um is not None else float("nan")
        print(
            f"{name:<10} {episode.tip_rmse_um:>12.4f} {reference:>12.4f} "
            f"{episode.tip_rmse_um - reference:>12.2e}"
        )
    print(f"simulate runs in {out}")


if __name__ == "__main__":
    main()
