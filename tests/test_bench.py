"""The benchmark runs end to end on tiny sizes and reports every row with sane numbers.

Not a timed test: no figure is compared against a target, only checked to be a finite,
positive number of a plausible kind (the machine may be busy).
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MODELS = ("SunPlanetWormGear", "WormDrive", "TorsenT1")
PEERS = ("FMU CS from C", "fmpy simulate_fmu CS", "fmpy simulate_fmu ME",
         "rumoca (auto solver, default tolerance)", "rumoca (rk-like, rtol = atol = 1e-10)",
         "numpy oracle")


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    md, js = out / "benchmark.md", out / "benchmark.json"
    r = subprocess.run([sys.executable, str(REPO / "scripts" / "bench.py"), "--quick",
                        "--out", str(md), "--json", str(js)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return md.read_text(), json.loads(js.read_text()), r.stdout, out


def positive(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0


def test_table_is_printed_and_written(bench):
    text, _, stdout, _ = bench
    assert text.strip() in stdout
    assert text.count("\n| ") > 30  # one table, many rows
    for heading in ("Per step from C", "Per step through fmpy FMU2Slave", "Scenario WormDrive",
                    "Scenario TorsenT1", "Build and size", "Sweep", "Step-time distribution",
                    "Targets"):
        assert f"| **{heading}" in text, heading


def test_machine_is_named_without_paths(bench):
    text, res, _, _ = bench
    machine = res["machine"]
    assert machine["cpu"] and machine["cores"] >= 1 and machine["compiler"]
    assert machine["cpu"] in text and machine["compiler"] in text
    header = text.split("| Item |")[0]
    assert str(REPO) not in text and "/tmp" not in header


def test_per_step_rows(bench):
    text, res, _, _ = bench
    for name in MODELS:
        c = res["c_step"][name]
        for kind in ("cs", "me", "floor"):
            assert positive(c[kind]["wall"]) and positive(c[kind]["cpu"]), (name, kind)
            assert len(c[kind]["reps"]) == res["sizes"]["c_reps"]
        # an FMU step does at least what the floor does (model evaluation), far under 1 ms
        assert c["cs"]["wall"] < 1e6
        assert positive(res["fmpy_step"][name]["wall"])
        for label in ("CS step (set inputs", "ME evaluation", "physics floor",
                      "CS step via FMU2Slave"):
            assert f"| {name}: {label}" in text


def test_scenario_rows(bench):
    text, res, _, _ = bench
    for key in ("worm_drive", "torsen"):
        sc = res["scenarios"][key]
        rows = {r["peer"]: r for r in sc["rows"]}
        assert tuple(rows) == PEERS
        for peer, r in rows.items():
            assert positive(r["wall_s"]), (key, peer, r["note"])
            assert positive(r["ratio"])
            assert r["deviation"] is not None and 0 <= r["deviation"] < 1.0, (key, peer)
            assert f"| {peer} |" in text
        assert rows["FMU CS from C"]["ratio"] == pytest.approx(1.0)
        # the FMU agrees with the oracle reference in both hosts
        assert rows["FMU CS from C"]["deviation"] < 1e-6
        assert rows["fmpy simulate_fmu CS"]["deviation"] < 1e-6


def test_build_and_sweep_rows(bench):
    text, res, _, _ = bench
    b = res["build"]
    assert positive(b["total_s"])
    assert set(b["size_kb"]) == set(MODELS) and all(positive(v) for v in b["size_kb"].values())
    rows = res["sweep"]["rows"]
    ns = res["sizes"]["sweep"]
    assert sorted({r["n"] for r in rows}) == sorted(ns)
    assert {r["threads"] for r in rows} >= {1}
    for r in rows:
        assert positive(r["wall_s"]) and positive(r["per_scenario_us"])
        assert positive(r["linearity"]) and positive(r["speedup"])
        assert f"| N = {r['n']}, {r['threads']} thread" in text


def test_targets_rows(bench):
    text, res, _, _ = bench
    # 8 scenario, build and size targets, 3 of the step cost against the floor, 4 per stiff
    # case (CS from C, fmpy CS, fmpy ME, fmpy ME with ramped inputs), one per step-time row,
    # 8 accuracy levels per work-precision scenario
    assert len(res["targets"]) == (8 + 3 + 4 * len(res["stiff"]) + len(res["latency"]["rows"])
                                   + 8 * len(res["work_precision"]["scenarios"]))
    for t in res["targets"]:
        assert isinstance(t["met"], bool)
        assert f"| {t['target']} |" in text


def test_step_time_rows(bench):
    """Every regime of issue 20 in every configuration the FMU has, with ordered
    quantiles of at least the clock's own cost and the allocations counted."""
    text, res, _, _ = bench
    lat = res["latency"]
    regimes = {r["key"] for r in lat["rows"]}
    assert regimes == {"gear", "torsen_smooth", "torsen_stick_slip", "torsen_self_locking",
                       "torsen_stiff", "worm_drive", "worm_creep", "worm_heavy_hoist",
                       "worm_heavy_self_locking"}
    assert {r["fmu"] for r in lat["rows"]} == set(MODELS)
    for r in lat["rows"]:
        q = [r[k] for k in ("median", "p99", "p99.9", "p99.99", "max")]
        assert all(positive(x) for x in q) and q == sorted(q), r
        noise = [r["noise"][k] for k in ("median", "p99", "p99.9", "p99.99", "max")]
        assert all(positive(x) for x in noise) and noise == sorted(noise), r
        assert r["steps"] == res["sizes"]["latency_steps"]
        assert isinstance(r["allocations"], int) and r["allocations"] >= 0
        assert r["evaluations"] is None or r["evaluations"] >= 1
        assert f"| {r['title']}, {r['config']} |" in text


def test_work_precision_rows(bench):
    """One scenario per FMU with dynamics plus changing inputs; our CS agrees with its
    reference, looser settings of the others err more than tight ones, and the plot is
    written next to the report."""
    text, res, _, out = bench
    wp = res["work_precision"]
    assert set(wp["scenarios"]) == {"worm_startup", "torsen_slip", "torsen_changing"}
    for key, sc in wp["scenarios"].items():
        methods = {r["method"] for r in sc["rows"]}
        assert {"our CS", "our ME + fmpy CVode"} <= methods
        assert ({"omc Euler", "omc CVODE"} <= methods) == (wp["omc"] is None), wp["omc"]
        for r in sc["rows"]:
            assert positive(r["per_sim_s"]) and 0 <= r["error"] < 1.0, (key, r)
        ours = [r for r in sc["rows"] if r["method"] == "our CS"]   # loosest tolerance first
        assert ours[-1]["error"] < 1e-6 and ours[0]["error"] >= ours[-1]["error"], (key, ours)
        euler = [r for r in sc["rows"] if r["method"] == "omc Euler"]
        if len(euler) > 1:   # first order: a 10x smaller step errs less
            assert euler[-1]["error"] < euler[0]["error"]
        assert f"**{sc['title']}**" in text
    png = out / "work-precision.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "](work-precision.png)" in text


# the Jacobian benchmark (scripts/bench_jacobian.py) is a plain build's: not in the sanitized
# suite, whose FMUs need the ASan runtime that its C driver does not preload
def test_jacobian_benchmark_script_reports_every_fmu(native_fmu_dir, tmp_path):
    """scripts/bench_jacobian.py --quick: a row per FMU with both costs measured."""
    from wormgear import fmubuild
    out, figures = tmp_path / "j.md", tmp_path / "j.json"
    r = subprocess.run([sys.executable, str(fmubuild.REPO / "scripts" / "bench_jacobian.py"),
                        "--quick", "--fmu-dir", str(native_fmu_dir), "--out", str(out),
                        "--json", str(figures)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    data = json.loads(figures.read_text())
    assert set(data) == set(fmubuild.MODEL_NAMES)
    for name, row in data.items():
        assert row["exact"] > 0 and row["differences"] > 0, (name, row)
        assert f"| {name} |" in out.read_text()
