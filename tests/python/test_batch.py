"""arap.batch on a LocalCluster of two workers, with bad scenarios in the list."""

import json

import numpy as np

import arap
from arap.batch import run_batch
from conftest import scenario_path


def test_batch_writes_results_and_names_failures(shared, tmp_path):
    good = [scenario_path(shared, "bar1_bend.json"), scenario_path(shared, "square_21_bend.json")]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "bad", "mesh": str(shared / "meshes" / "bar1.obj"),
                               "fixed": [0, 10**7], "handles": []}))
    missing = tmp_path / "missing.json"
    summary = run_batch([good[0], bad, good[1], missing], tmp_path / "out", workers=2)
    assert len(summary["results"]) == 4
    assert summary["failed"] == [str(bad), str(missing)]
    assert summary["succeeded"] == [str(good[0]), str(good[1])]
    errors = {r["scenario"]: r["error"] for r in summary["results"] if not r["ok"]}
    assert errors[str(bad)].startswith("ValueError") and "out of range" in errors[str(bad)]
    assert errors[str(missing)].startswith("FileNotFoundError")
    for path in good:
        entry = next(r for r in summary["results"] if r["scenario"] == str(path))
        V, F = arap.read_mesh(entry["mesh"])
        pose, report = arap.deform(path, backend="cpu")
        assert np.array_equal(V, pose)
        written = json.loads(open(entry["report"]).read())
        assert set(written) == set(report) and written["converged"]
