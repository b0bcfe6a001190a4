"""cProfile of simbench's closed loop (observe -> act -> track -> step), reset excluded.

Prints the functions with the largest share of the loop, by cumulative and by self time. With
``--collect-with DRIVER`` it profiles DAgger collection episodes instead (``simbench collect --driver DRIVER``:
DRIVER drives, pdm-closed labels every frame, the shard's arrays are built; the agents are built once before).
To profile other code (e.g. an older commit unpacked in DIR), run it with PYTHONPATH=DIR from DIR.
Usage: python benchmarks/profile_loop.py [--scenario highway ...] [--agent idm] [--seeds 1 2] [--top 25]
       python benchmarks/profile_loop.py --collect-with teacher --scenario merge --scenario roundabout ...
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from simbench.agent import make_agent
from simbench.backends import make_backend
from simbench.collect import collect_episode
from simbench.runner import ClosedLoop
from simbench.scenario import load_scenario


def _name(key: tuple[str, int, str]) -> str:
    path, line, function = key
    for marker in ("site-packages/", "/simbench/", "/agents/"):
        if marker in path:
            path = path.split(marker, 1)[1] if marker == "site-packages/" else marker[1:] + path.split(marker, 1)[1]
            break
    return f"{path}:{line}({function})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", action="append", help="repeatable; default: highway")
    parser.add_argument("--agent", default="idm")
    parser.add_argument("--collect-with", metavar="DRIVER", help="profile collection episodes driven by DRIVER")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    scenarios = args.scenario or ["highway"]
    if args.collect_with:  # imports and weights: not profiled
        make_agent(args.collect_with)
        make_agent("pdm-closed")
        for name in scenarios:
            make_backend(load_scenario(name))
    profile, steps = cProfile.Profile(), 0
    for spec in map(load_scenario, scenarios):
        for seed in args.seeds:
            if args.collect_with:
                profile.enable()
                steps += len(collect_episode(spec, seed, "pdm-closed", False, args.collect_with)["step"])
                profile.disable()
                continue
            agent = make_agent(args.agent)
            loop = ClosedLoop(spec, agent.inputs)
            agent.reset(spec, seed)
            loop.reset(seed)
            profile.enable()
            while not loop.done:
                loop.apply(agent.act(loop.observe()))
            profile.disable()
            steps += len(loop.worlds) - 1
    stats = pstats.Stats(profile).stats
    total = sum(row[2] for row in stats.values())
    what = f"collection driven by {args.collect_with}, frames" if args.collect_with else f"{args.agent}, steps"
    print(f"{', '.join(scenarios)}, {what}: {steps}, {1000 * total / steps:.1f} ms each under cProfile")
    rows = [(row[3], row[2], row[1], _name(key)) for key, row in stats.items()]
    print("share of the loop, cumulative (calls):")
    for cumulative, _, calls, name in sorted(rows, reverse=True)[: args.top]:
        print(f"  {100 * cumulative / total:5.1f}%  {name}  ({calls})")
    print("share of the loop, self time:")
    for _, own, _, name in sorted(rows, key=lambda row: -row[1])[: args.top // 2]:
        print(f"  {100 * own / total:5.1f}%  {name}")


if __name__ == "__main__":
    main()
