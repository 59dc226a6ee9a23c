"""Validate a capability map: soundness, completeness, sampled maps at equal time, uniformity.

Usage: ``python scripts/validate_capability.py [--model human-left] [--resolution 0.05]
[--orientations 200] [--out results/capmap] [--sound 1000] [--complete 2000]
[--compare-resolution 0.05] [--compare-orientations 200] [--budget S]``. Builds (or resumes)
the map with :func:`arm_ik.capability.build_map`, then runs :mod:`arm_ik.capability.validate`
and :mod:`arm_ik.capability.sampled` and prints every number ``docs/capability.md`` quotes;
writes ``validation.json`` and the cells-found-vs-time figure
(``plots/capmap_sampled.png``/``.svg``) next to the map.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from arm_ik import load_arm
from arm_ik.capability import MapSpec, build_map, load, plan_map, sampled
from arm_ik.capability import validate as v
from arm_ik.cluster import ClusterSpec


def _diagnosis(d: v.Diagnosis) -> dict[str, object]:
    return {"cell": list(d.cell), "q": d.q.tolist(), "position_error_m": d.position_error,
            "orientation_error_rad": d.orientation_error,
            "reached_pose_feasible": d.reached_pose_feasible, "limit_violation_rad": d.violation,
            "violating_joints": list(d.joints), "explained": d.explained}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="human-left")
    p.add_argument("--resolution", type=float, default=0.05)
    p.add_argument("--orientations", type=int, default=200)
    p.add_argument("--out", default="results/capmap")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--overwrite", action="store_true", help="replace a map with other settings")
    p.add_argument("--sound", type=int, default=1000, help="reachable cells to solve")
    p.add_argument("--complete", type=int, default=2000, help="unreachable cells for DLS")
    p.add_argument("--dls-budget", type=float, default=v.COMPLETENESS_BUDGET)
    p.add_argument("--compare-resolution", type=float, default=None)
    p.add_argument("--compare-orientations", type=int, default=None)
    p.add_argument("--budget", type=float, default=None, help="time per sampled map [s]")
    p.add_argument("--probes", type=int, default=1_000_000)
    p.add_argument("--skip", default="", help="comma-separated: sound,complete,compare,uniform")
    args = p.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    arm = load_arm(args.model)
    out = Path(args.out)
    spec = MapSpec(model=args.model, resolution=args.resolution, orientations=args.orientations)
    summary = build_map(
        arm, spec, out, cluster=ClusterSpec(workers=args.workers), overwrite=args.overwrite
    )
    print(summary.line(), flush=True)
    ds = load(out)
    report: dict[str, object] = {"map": summary.as_dict()}
    if "sound" not in skip:
        t = time.perf_counter()
        s = v.check_soundness(arm, ds, args.sound)
        report["soundness"] = {
            "cells": len(s.cells), "successes": int(s.success.sum()),
            "max_position_error_m": float(s.position_error.max()),
            "max_orientation_error_rad": float(s.orientation_error.max()),
            "failures": s.failures.tolist(), "seconds": time.perf_counter() - t,
        }  # fmt: skip
        print("soundness:", json.dumps(report["soundness"]), flush=True)
    if "complete" not in skip:
        c = v.check_completeness(arm, ds, args.complete, time_budget=args.dls_budget,
                                 workers=args.workers)  # fmt: skip
        report["completeness"] = {
            "cells": len(c.cells), "dls_successes": int(c.success.sum()), "seconds": c.seconds,
            "options": c.options, "unexplained": len(c.bugs),
            "successes": [_diagnosis(d) for d in c.diagnoses],
        }  # fmt: skip
        print("completeness:", json.dumps(report["completeness"]), flush=True)
    if "uniform" not in skip:
        sets = {"super-fibonacci": MapSpec(model=args.model, orientations=args.orientations)}
        for k, r in ((50, 4), (25, 8)):
            if k * r == args.orientations:
                sets[f"zacharias {k}x{r}"] = MapSpec(model=args.model, orientations=None,
                                                      directions=k, rolls=r)  # fmt: skip
        report["uniformity"] = {}
        for name, sp in sets.items():
            u = v.orientation_uniformity(plan_map(arm, sp).orientations, probes=args.probes)
            report["uniformity"][name] = {  # type: ignore[index]
                "n": u.n, "covering_radius_deg": float(np.degrees(u.covering_radius)),
                "mean_distance_deg": float(np.degrees(u.mean_distance)),
                "bound_deg": float(np.degrees(u.bound)), "ratio": u.ratio,
                "random_covering_radius_deg": float(np.degrees(u.random_covering_radius)),
                "smallest_bin": u.smallest_cell, "largest_bin": u.largest_cell,
                "probes": u.probes,
            }  # fmt: skip
        print("uniformity:", json.dumps(report["uniformity"]), flush=True)
    if "compare" not in skip:
        cspec = MapSpec(model=args.model,
                        resolution=args.compare_resolution or args.resolution,
                        orientations=args.compare_orientations or args.orientations)  # fmt: skip
        cmp = sampled.compare_sampled_maps(arm, cspec, budget=args.budget)
        ds_c = ds
        if cspec != spec:  # the diagnoses need the compared map's cells
            build_map(
                arm,
                cspec,
                out.with_name(out.name + "_compare"),
                cluster=ClusterSpec(workers=args.workers),
            )
            ds_c = load(out.with_name(out.name + "_compare"))
        report["sampled"] = {
            "spec": cspec.as_dict(), "truly_reachable": cmp.truly_reachable,
            "exact_seconds": cmp.exact_seconds, "budget": cmp.budget,
            "found": {k: cmp.found(k) for k in cmp.curves}, "fk_samples": cmp.fk_samples,
            "fk_false_cells": cmp.fk_false, "dls_cells": cmp.dls_cells,
            "dls_false_successes": cmp.dls_false, "dls_stride": cmp.dls_stride,
            "curves": cmp.curves, "fk_false_curve": cmp.fk_false_curve,
        }  # fmt: skip
        report["sampled"]["dls_false_diagnoses"] = [  # type: ignore[index]
            _diagnosis(v.diagnose(arm, ds_c, cell, q, pe, oe))
            for cell, q, pe, oe in cmp.dls_false_cells
        ]  # fmt: skip
        brief = {k: x for k, x in report["sampled"].items() if "curve" not in k}
        print("sampled maps:", json.dumps(brief), flush=True)
        from arm_ik.plots import plot_cells_found, save

        title = (f"{arm.name}, {cspec.resolution:g} m × {cspec.describe()}: "
                 f"{cmp.truly_reachable:,} truly reachable cells")  # fmt: skip
        marks = ("FK-sampled: cells marked whose centre pose is unreachable", cmp.fk_false_curve)
        fig = plot_cells_found(cmp.curves, cmp.truly_reachable, title=title, false_marks=marks)
        paths = save(fig, out / "plots", "capmap_sampled")
        print("plot:", paths[0])
    (out / "validation.json").write_text(json.dumps(report, indent=2) + "\n")
    print("wrote", out / "validation.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
