"""Check that two results files (``simbench run --out``) hold the same episodes with the same scores.

Every field of every episode must be equal (floats exactly: JSON keeps all their bits) except the
timing fields, which measure the machine.  Used to show that a speed-up changes no episode.
Usage: python benchmarks/compare_scores.py before.jsonl after.jsonl
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

TIMING_FIELDS = {"latency_ms", "wall_s"}


def load(path: Path) -> dict[tuple[str, str, int], dict]:
    records = (json.loads(line) for line in path.read_text().splitlines() if line.strip())
    return {(r["agent"], r["scenario"], int(r["seed"])): r for r in records}


def same(a: object, b: object) -> bool:
    """Equal, counting NaN equal to NaN (a score a run could not compute is the same non-value)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    args = parser.parse_args()
    before, after = load(args.before), load(args.after)
    problems = [f"only in {args.before}: {key}" for key in sorted(before.keys() - after.keys())]
    problems += [f"only in {args.after}: {key}" for key in sorted(after.keys() - before.keys())]
    for key in sorted(before.keys() & after.keys()):
        old, new = before[key], after[key]
        for field in sorted((old.keys() | new.keys()) - TIMING_FIELDS):
            if not same(old.get(field), new.get(field)):
                problems.append(f"{key} {field}: {old.get(field)!r} != {new.get(field)!r}")
    compared = len(before.keys() & after.keys())
    print(f"{compared} episodes compared on every field but {sorted(TIMING_FIELDS)}: {len(problems)} differences")
    for problem in problems[:50]:
        print("  " + problem)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
