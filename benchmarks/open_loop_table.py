"""Open-loop table of the learned planners: the general open-loop mode (`simbench run --mode open-loop`) on
evaluation seeds, i.e. each agent moved along the reference planner's logged episodes, every plan compared with
the expert's plan (L2 at 1 / 2 / 3 s, collision with the logged future boxes) and scored as NAVSIM scores one.

Usage: python benchmarks/open_loop_table.py [--agent teacher --agent ego-mlp] [--scenario merge] [--episodes 20]
"""

from __future__ import annotations

import argparse

from simbench.executors import iter_results
from simbench.leaderboard import build_leaderboard
from simbench.modes import OPEN_LOOP, REPLAY
from simbench.runner import Job

AGENTS = ("teacher", "teacher-bc", "teacher-no-rl", "teacher-focal", "teacher-no-recovery", "ego-mlp")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", action="append", help=f"repeatable; default: {', '.join(AGENTS)}")
    parser.add_argument("--scenario", action="append", help="repeatable; default: merge")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    agents, scenarios = args.agent or AGENTS, args.scenario or ["merge"]
    seeds = range(args.seed, args.seed + args.episodes)
    jobs = [Job(a, s, seed, OPEN_LOOP, REPLAY) for a in agents for s in scenarios for seed in seeds]
    headline = {row["agent"]: row for row in build_leaderboard(list(iter_results(jobs, args.workers)))}  # mean last
    print(f"open loop on {', '.join(scenarios)}, seeds {seeds.start}-{seeds.stop - 1}")
    print("| agent | L2 1 s (m) | L2 2 s (m) | L2 3 s (m) | collision | open-loop PDMS |")
    print("|---|---|---|---|---|---|")
    for agent in agents:
        row = headline[agent]
        if row["l2_1s"] is None:  # every episode failed
            print(f"| `{agent}` | - | - | - | - | {row['pdms']:.3f} |")
            continue
        print(
            f"| `{agent}` | {row['l2_1s']:.2f} | {row['l2_2s']:.2f} | {row['l2_3s']:.2f} "
            f"| {100 * row['plan_collision']:.1f}% | {row['pdms']:.3f} |"
        )


if __name__ == "__main__":
    main()
