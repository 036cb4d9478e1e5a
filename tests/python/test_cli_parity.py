"""The module against `arap deform` on the shared scenarios: same pose, same report."""

import json
import subprocess

import numpy as np
import pytest

import arap
from conftest import scenario_path

# Small scenarios (a second or less each), every energy and weight kind among them.
SCENARIOS = ["bar1_bend.json", "square_21_bend.json", "armadillo_1k_bend.json",
             "bar1_bend_sr.json"]
# Figures that are measured times, different from run to run.
TIMES = {"factorize_ms", "ms", "local_ms", "global_ms", "accel_ms"}


def run_cli(cli, scenario, tmp_path, *extra):
    out, report = tmp_path / "cli.obj", tmp_path / "cli.json"
    subprocess.run([cli, "deform", str(scenario), "-o", str(out), "--report", str(report),
                    *extra], check=True, capture_output=True)
    V, _ = arap.read_mesh(out)
    return V, json.loads(report.read_text())


def diagonal(V):
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


@pytest.mark.parametrize("name", SCENARIOS)
def test_deform_matches_cli(cli, shared, tmp_path, name):
    scenario = scenario_path(shared, name)
    cli_pose, cli_report = run_cli(cli, scenario, tmp_path, "--backend", "cpu")
    pose, report = arap.deform(scenario, backend="cpu")
    assert pose.shape == cli_pose.shape and pose.dtype == np.float64
    rest = arap.load_scenario(scenario).V
    assert np.abs(pose - cli_pose).max() <= 1e-12 * diagonal(rest)
    assert set(report) == set(cli_report)
    for key, value in cli_report.items():
        if key == "iterations":
            assert len(report[key]) == len(value)
            for mine, theirs in zip(report[key], value):
                assert set(mine) == set(theirs)
                for k in theirs:
                    if k not in TIMES:
                        assert mine[k] == pytest.approx(theirs[k], rel=1e-9, abs=1e-15), k
        elif key == "energy":
            assert report[key] == pytest.approx(value, rel=1e-12)
        elif key not in TIMES:
            assert report[key] == value, key


def test_solver_first_solve_matches_cli(cli, shared, tmp_path):
    scenario = scenario_path(shared, "bar1_bend.json")
    cli_pose, cli_report = run_cli(cli, scenario, tmp_path, "--backend", "cpu")
    s = arap.load_scenario(scenario)
    solver = arap.Solver.from_scenario(s, backend="cpu")
    pose = solver.solve(s.targets)
    assert np.abs(pose - cli_pose).max() <= 1e-12 * diagonal(s.V)
    assert solver.iterations == len(cli_report["iterations"])
    assert solver.converged == cli_report["converged"]
    assert solver.energy == pytest.approx(cli_report["energy"], rel=1e-12)
    assert set(solver.report(s.name, s.mesh_path)) == set(cli_report)


def test_default_backend_report_fields(cli, shared, tmp_path):
    scenario = scenario_path(shared, "square_21_bend.json")
    cli_pose, cli_report = run_cli(cli, scenario, tmp_path)
    pose, report = arap.deform(scenario)
    assert set(report) == set(cli_report)
    assert report["backend"] == cli_report["backend"]
    # On a GPU the local step computes in float: equal to what float allows.
    tol = 1e-12 if report["backend"] == "cpu" else 1e-5
    assert np.abs(pose - cli_pose).max() <= tol * diagonal(pose)


def test_iteration_limit_matches_cli(cli, shared, tmp_path):
    scenario = scenario_path(shared, "bar1_bend.json")
    cli_pose, cli_report = run_cli(cli, scenario, tmp_path, "--backend", "cpu",
                                   "--iterations", "7", "--tolerance", "0", "--accel", "none")
    pose, report = arap.deform(scenario, backend="cpu", max_iterations=7, tolerance=0,
                               accel="none")
    assert len(report["iterations"]) == 7 and report["accel"] == "none"
    assert not report["converged"]
    assert np.abs(pose - cli_pose).max() <= 1e-12 * diagonal(pose)
