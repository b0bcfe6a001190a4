"""Draw docs/bev-channels.png: the student's raster of one merge frame, every channel labelled.

Usage: python docs/bev_channels.py [--scenario merge] [--seed 3] [--seconds 6] [--out docs/bev-channels.png]
The idm agent drives the episode up to --seconds; the raster is the one the shipped student reads then.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from agents.distilldrive.agent import WEIGHTS  # noqa: E402
from agents.idm import IDMAgent  # noqa: E402
from simbench.checkpoints import load_metadata  # noqa: E402
from simbench.observe.bev import CHANNELS, GREY_CHANNELS, BevConfig  # noqa: E402
from simbench.runner import ClosedLoop  # noqa: E402
from simbench.scenario import load_scenario  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="merge")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--out", type=Path, default=Path("docs/bev-channels.png"))
    args = parser.parse_args()
    spec = load_scenario(args.scenario)
    config = BevConfig(**load_metadata(WEIGHTS / "student.safetensors")["bev"])
    agent = IDMAgent()
    loop = ClosedLoop(spec, agent.inputs | {"bev"}, config)
    loop.reset(args.seed)
    agent.reset(spec, args.seed)
    while loop.world.t < args.seconds and not loop.done:
        loop.apply(agent.act(loop.observe()))
    raster = loop.observe().bev
    figure, axes = plt.subplots(2, 6, figsize=(15, 6.6))
    for index, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if index >= len(CHANNELS):
            continue
        name = CHANNELS[index]
        ax.imshow(raster[index], cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        ax.plot(*loop.bev.centre, marker="+", color="red", markersize=8)  # the ego's reference point
        values = "grey 1-255" if name in GREY_CHANNELS else "0 / 255"
        ax.set_title(f"{index}: {name}\n({values})", fontsize=9)
    figure.suptitle(
        f"{spec.name}, seed {args.seed}, t = {loop.world.t:.1f} s: {config.size} x {config.size} px at "
        f"{config.resolution} m/px, {config.metres_ahead:.1f} m ahead, {config.metres_behind:.1f} m behind; "
        "ego (+) drives up the image",
        fontsize=10,
    )
    figure.tight_layout(rect=(0, 0, 1, 0.94), h_pad=2.0)
    figure.savefig(args.out, dpi=80)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
