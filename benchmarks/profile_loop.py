"""cProfile of simbench's closed loop (observe -> act -> track -> step), reset excluded.

Prints the functions with the largest share of the loop, by cumulative and by self time.
To profile other code (e.g. an older commit unpacked in DIR), run it with PYTHONPATH=DIR from DIR.
Usage: python benchmarks/profile_loop.py [--scenario highway] [--agent idm] [--seeds 1 2] [--top 25]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from simbench.agent import make_agent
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
    parser.add_argument("--scenario", default="highway")
    parser.add_argument("--agent", default="idm")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    spec = load_scenario(args.scenario)
    profile, steps = cProfile.Profile(), 0
    for seed in args.seeds:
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
    print(f"{args.scenario}, {args.agent}: {steps} steps, {1000 * total / steps:.1f} ms per step under cProfile")
    rows = [(row[3], row[2], row[1], _name(key)) for key, row in stats.items()]
    print("share of the loop, cumulative (calls):")
    for cumulative, _, calls, name in sorted(rows, reverse=True)[: args.top]:
        print(f"  {100 * cumulative / total:5.1f}%  {name}  ({calls})")
    print("share of the loop, self time:")
    for _, own, _, name in sorted(rows, key=lambda row: -row[1])[: args.top // 2]:
        print(f"  {100 * own / total:5.1f}%  {name}")


if __name__ == "__main__":
    main()
