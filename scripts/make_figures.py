"""Regenerate every figure the docs show (``docs/img/*.png``) from library calls.

Usage: ``.venv/bin/python scripts/make_figures.py [--only NAME ...] [--sweep-dir DIR] [--out DIR]``

* ``sweep_reachability.png``, ``sweep_error_cdfs.png`` (``docs/sweeps.md``): the default paper-arm
  sweep, i.e. what ``arm-ik sweep`` runs with no arguments. The sweep is run (or resumed) in
  ``--sweep-dir`` (default ``results/figures-sweep/``), so a finished one there is reused as it
  is (``--sweep-dir /tmp/sw`` after ``arm-ik sweep --out /tmp/sw`` reuses that one). A
  directory holding a sweep run with other settings (e.g. by an older version) is refused:
  delete it or pass another ``--sweep-dir``. DLS stops on iteration and restart caps, so a
  rerun gives the same figures.
* ``human_reach_swivel.png`` (``docs/human_arm.md``): feasible swivel sets along the example
  reach task of :mod:`arm_ik.analytic.reach` on ``human-left`` (about 3 s).

The script prints the numbers the docs quote next to each figure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pyarrow.parquet as pq
from matplotlib.figure import Figure

import arm_ik
from arm_ik.analytic import reach
from arm_ik.exceptions import SweepError
from arm_ik.plots import plot_error_cdfs, plot_reach_swivel, plot_reachability
from arm_ik.sweep import SweepConfig, run_sweep

ROOT = Path(__file__).resolve().parents[1]
DPI = 120
"""Resolution of the PNGs, the same as :func:`arm_ik.plots.save`."""
REACH_POINTS = 161
"""Points along the reach task (every 5 mm)."""
REACH_TASKS = {
    "palm forward, fingers up": reach.PALM_FORWARD_FINGERS_UP,
    "palm forward, fingers to the right": reach.PALM_FORWARD_FINGERS_RIGHT,
}
"""Title → fixed hand orientation of the reach tasks drawn in ``human_reach_swivel.png``."""
REACH_SWIVEL_FROM = -math.pi / 2
"""Lower edge [rad] of the drawn swivel window: keeps every feasible band of the tasks whole."""


def _write(fig: Figure, out: Path, stem: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.png"
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    print(f"  wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
    return path


def sweep_figures(out: Path, sweep_dir: Path) -> list[Path]:
    """The default sweep's reachability slices and error CDFs."""
    config = SweepConfig()
    start = time.perf_counter()
    table = run_sweep(arm_ik.load_arm(config.model), config, sweep_dir)
    seconds = time.perf_counter() - start
    print(f"  default sweep in {sweep_dir}: {table.num_rows} rows, {seconds:.1f} s")
    targets = pq.read_table(sweep_dir / "targets.parquet").to_pydict()
    spacing = next(s for k, s in zip(targets["target_set"], targets["grid_spacing"], strict=True)
                   if k == "grid")  # fmt: skip
    summary = json.loads((sweep_dir / "summary.json").read_text())
    for name, stats in summary["solvers"].items():
        rates = {k: f"{100 * v['success_rate']:.2f} %" for k, v in stats["by_target_set"].items()}
        print(f"  {name}: success {rates}")
    tolerances = (config.position_tolerance, config.orientation_tolerance)
    return [
        _write(plot_reachability(table, float(spacing)), out, "sweep_reachability"),
        _write(plot_error_cdfs(table, tolerances=tolerances), out, "sweep_error_cdfs"),
    ]


def reach_figure(out: Path, sweep_dir: Path) -> list[Path]:
    """Feasible swivel along the example reach task of the human left arm."""
    del sweep_dir  # not a sweep figure
    arm = arm_ik.load_arm("human-left")
    tasks = [reach.reach_task(arm, reach.EXAMPLE_START, reach.EXAMPLE_END, r, REACH_POINTS)
             for r in REACH_TASKS.values()]  # fmt: skip
    for title, task in zip(REACH_TASKS, tasks, strict=True):
        runs = ", ".join(f"{a:.3f}–{b:.3f} m {'feasible' if f else 'empty'}"
                         for a, b, f in task.runs())  # fmt: skip
        widest = int(task.total_length.argmax())
        print(f"  {title}: {runs}")
        relaxed_min = math.degrees(task.relaxed_total_length.min())
        print(f"    widest {math.degrees(task.total_length[widest]):.1f}° at "
              f"{task.arc_length[widest]:.3f} m (z = {task.positions[widest, 2]:.3f} m); "
              f"empty at {int(task.empty.sum())}/{len(task)} points, "
              f"{int(task.closed_by_relaxed.sum())} closed by the wrist limits alone; "
              f"without wrist limits at least {relaxed_min:.1f}°")  # fmt: skip
    titles = [f"human-left: {t}" for t in REACH_TASKS]
    fig = plot_reach_swivel(tasks, titles=titles, swivel_from=REACH_SWIVEL_FROM)
    return [_write(fig, out, "human_reach_swivel")]


FIGURES: dict[str, Callable[[Path, Path], list[Path]]] = {
    "sweep": sweep_figures,
    "human_reach_swivel": reach_figure,
}
"""Figure group → function writing its PNGs into ``docs/img``."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=sorted(FIGURES), help="figure groups to draw")
    parser.add_argument("--sweep-dir", type=Path, default=ROOT / "results" / "figures-sweep",
                        help="where the default sweep is run or resumed")  # fmt: skip
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="output directory")
    args = parser.parse_args(argv)
    for name in args.only or FIGURES:
        print(f"{name}:")
        try:
            FIGURES[name](args.out, args.sweep_dir)
        except SweepError as err:
            print(f"make_figures: {err}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
