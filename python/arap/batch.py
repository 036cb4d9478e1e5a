"""Batch deformations on Dask: many scenarios across worker processes or machines.

    from arap.batch import run_batch
    summary = run_batch(["a.json", "b.json"], "out/")               # a local cluster
    summary = run_batch(paths, "out/", scheduler="tcp://host:8786")  # an existing cluster

Each scenario is deformed as ``arap deform`` does, on a worker, which writes
``OUT/<stem>.obj`` (or .ply) and ``OUT/<stem>_report.json`` (the ``--report`` fields). A
scenario that fails is reported with its error and does not stop the others. With no
scheduler a ``LocalCluster`` of ``workers`` single-threaded processes is started, and closed
at the end; a script that starts one keeps its work under ``if __name__ == "__main__":``, since
the worker processes import the script again. Workers of an existing cluster must be able to ``import arap`` (the same build on
their PYTHONPATH) and write to the output folder.

Also a command: ``python3 -m arap.batch SCENARIO... -o OUT [--scheduler ADDR] [--workers N]``
prints the summary as JSON and exits with 1 when a scenario failed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

__all__ = ["run_batch", "deform_to_files"]


def _output_names(paths):
    """One output stem per scenario: the file's stem, numbered where two would collide."""
    stems, seen = [], {}
    for p in paths:
        stem = os.path.splitext(os.path.basename(os.fspath(p)))[0] or "scenario"
        count = seen.get(stem, 0)
        seen[stem] = count + 1
        stems.append(stem if count == 0 else f"{stem}_{count}")
    return stems


def _write_text_atomically(path, text):
    tmp = os.path.join(os.path.dirname(path) or ".",
                       f".{os.path.basename(path)}.tmp-{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def deform_to_files(scenario_path, output_dir, stem, options=None):
    """Deforms one scenario and writes its mesh and report; runs on a worker.

    Returns a dict: ``scenario``, ``ok``, and either ``mesh``, ``report``, ``iterations``,
    ``converged``, ``energy``, ``seconds`` or ``error`` (``"ValueError: ..."``). Never raises
    for a bad scenario.
    """
    import arap  # on the worker

    options = dict(options or {})
    extension = options.pop("extension", ".obj")
    start = time.perf_counter()
    entry = {"scenario": os.fspath(scenario_path), "ok": False}
    try:
        pose, report = arap.deform(scenario_path, **options)
        scenario = arap.load_scenario(scenario_path, options.get("mesh_root", ""))
        mesh_path = os.path.join(output_dir, stem + extension)
        report_path = os.path.join(output_dir, stem + "_report.json")
        arap.write_mesh(mesh_path, pose, scenario.F)
        _write_text_atomically(report_path, json.dumps(report, indent=2) + "\n")
        entry.update(ok=True, mesh=mesh_path, report=report_path,
                     iterations=len(report["iterations"]), converged=report["converged"],
                     energy=report["energy"])
    except Exception as e:  # reported, not raised: one bad scenario must not stop the batch
        entry["error"] = f"{type(e).__name__}: {e}"
    entry["seconds"] = time.perf_counter() - start
    return entry


def _package_parent():
    """The folder holding the ``arap`` package, for the workers' PYTHONPATH."""
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_batch(scenarios, output_dir, scheduler=None, workers=2, *, tolerance=1e-8,
              max_iterations=None, accel="lbfgs", backend="cpu", mesh_root="",
              extension=".obj"):
    """Deforms every scenario in ``scenarios`` (paths) on a Dask cluster.

    ``scheduler``: the address of a running scheduler (``"tcp://host:8786"``), or None for a
    ``LocalCluster`` of ``workers`` processes. Results go to ``output_dir`` (created). The
    remaining keywords are those of ``arap.deform`` (backend defaults to ``cpu``: several
    workers on one GPU gain little) and ``extension`` (``.obj`` or ``.ply``).

    Returns a summary dict: ``results`` (one entry per scenario, in the given order, see
    ``deform_to_files``), ``succeeded`` and ``failed`` (scenario paths), ``output_dir``,
    ``seconds``.
    """
    from dask.distributed import Client, LocalCluster

    if extension not in (".obj", ".ply"):
        raise ValueError("extension must be .obj or .ply")
    paths = [os.path.abspath(os.fspath(p)) for p in scenarios]
    output_dir = os.path.abspath(os.fspath(output_dir))
    os.makedirs(output_dir, exist_ok=True)
    options = {"tolerance": tolerance, "max_iterations": max_iterations, "accel": accel,
               "backend": backend, "mesh_root": os.fspath(mesh_root), "extension": extension}
    start = time.perf_counter()

    cluster = None
    if scheduler is None:
        # Worker processes are spawned, not forked: they find the package through PYTHONPATH.
        parent = _package_parent()
        path = os.environ.get("PYTHONPATH", "")
        if parent not in path.split(os.pathsep):
            os.environ["PYTHONPATH"] = parent + (os.pathsep + path if path else "")
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        stems = _output_names(paths)
        futures = [client.submit(deform_to_files, p, output_dir, s, options, pure=False)
                   for p, s in zip(paths, stems)]
        results = []
        for p, future in zip(paths, futures):
            try:
                results.append(future.result())
            except Exception as e:  # the worker itself failed (it died, or could not import)
                results.append({"scenario": p, "ok": False,
                                "error": f"{type(e).__name__}: {e}"})
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return {
        "results": results,
        "succeeded": [r["scenario"] for r in results if r["ok"]],
        "failed": [r["scenario"] for r in results if not r["ok"]],
        "output_dir": output_dir,
        "seconds": time.perf_counter() - start,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python3 -m arap.batch",
        description="Deform scenarios on a Dask cluster; writes OUT/<stem>.obj and "
                    "OUT/<stem>_report.json for each and prints a JSON summary.")
    parser.add_argument("scenarios", nargs="+", help="scenario files (JSON)")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("--scheduler", help="scheduler address (default: a local cluster)")
    parser.add_argument("--workers", type=int, default=2,
                        help="local cluster's worker processes (default 2)")
    parser.add_argument("--tolerance", type=float, default=1e-8)
    parser.add_argument("--iterations", type=int, default=None)
    parser.add_argument("--backend", default="cpu", help="cpu, gpu or auto (default cpu)")
    parser.add_argument("--mesh-root", default="")
    args = parser.parse_args(argv)
    summary = run_batch(args.scenarios, args.output, args.scheduler, args.workers,
                        tolerance=args.tolerance, max_iterations=args.iterations,
                        backend=args.backend, mesh_root=args.mesh_root)
    json.dump(summary, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 1 if summary["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
