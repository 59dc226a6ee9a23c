"""How often the paper's printed algorithm works across the workspace of an arm (prints a report).

A thin caller of :mod:`arm_ik.paper.workspace`.

Usage: ``.venv/bin/python scripts/paper_workspace.py [--model paper] [--n 100000] [--seed 2010]``
"""

from __future__ import annotations

import argparse

from arm_ik.catalog import BUILTIN_MODELS
from arm_ik.paper.workspace import DEFAULT_MODEL, DEFAULT_N, DEFAULT_SEED, report, run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default=DEFAULT_MODEL, choices=list(BUILTIN_MODELS))
    parser.add_argument("--n", type=int, default=DEFAULT_N, help="number of targets")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="rng seed")
    parser.add_argument("--fallback", default=None, help="solver for Step-four failures (dls)")
    args = parser.parse_args(argv)
    ws = run(args.n, args.seed, args.fallback, args.model)
    print("\n".join(report(ws, args.seed, args.fallback)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
