"""Execute the notebooks and keep the executed copies (git-ignored) in results/notebooks/.

Usage: ``python scripts/run_notebooks.py [--full] [--update-docs] [NAME ...]``. ``--full``
sets ``ARM_IK_FULL=1``: the notebooks then use their research sizes instead of the test sizes.
``--update-docs`` copies each notebook's key figure to ``docs/img/`` (what README shows).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
KEY_FIGURES = {
    "01_case_study": ("01_paper_statuses.png", "nb01_paper_statuses.png"),
    "02_accuracy": ("02_accuracy_error_cdfs.png", "nb02_error_cdfs.png"),
    "03_reachability": ("03_reachability_human_left.png", "nb03_reachability_human_left.png"),
    "04_human_arm": ("04_human_reach_swivel.png", "human_reach_swivel.png"),
    "05_capability_map": ("05_capmap_slices.png", "nb05_capmap_slices.png"),
    "06_trajectories": ("06_trajectory_jumps.png", "nb06_trajectory_jumps.png"),
}
"""Notebook → (figure it writes, name of its copy in docs/img/)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="research sizes (slow)")
    parser.add_argument("--update-docs", action="store_true",
                        help="copy each notebook's key figure to docs/img/")  # fmt: skip
    parser.add_argument("names", nargs="*", help="notebook names (default: all)")
    args = parser.parse_args(argv)
    if args.full:
        os.environ["ARM_IK_FULL"] = "1"
    out = ROOT / "results" / "notebooks"
    out.mkdir(parents=True, exist_ok=True)
    os.environ["ARM_IK_NOTEBOOK_OUT"] = str(out)
    paths = sorted((ROOT / "notebooks").glob("*.ipynb"))
    if args.names:
        paths = [p for p in paths if p.stem in args.names or p.name in args.names]
    for path in paths:
        print(f"running {path.name} ({'full' if args.full else 'small'} size) ...", flush=True)
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=3600, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()  # fmt: skip
        nbformat.write(nb, out / path.name)
        print(f"  wrote {out / path.name}")
        if args.update_docs and path.stem in KEY_FIGURES:
            made, copy = KEY_FIGURES[path.stem]
            shutil.copyfile(out / made, ROOT / "docs" / "img" / copy)
            print(f"  copied {made} to docs/img/{copy}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
