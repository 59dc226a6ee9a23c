"""Workspace sweep: `python scripts/sweep.py [ARGS]` is `arm-ik sweep [ARGS]`.

See `arm-ik sweep --help` and docs/sweeps.md.
"""

from __future__ import annotations

import sys

from arm_ik.cli import main

if __name__ == "__main__":
    sys.exit(main(["sweep", *sys.argv[1:]]))
