"""The benchmark command (cceea.bench): it runs, prints its table, writes complete JSON, and rejects bad options.

Never asserts a speed: timings depend on the machine and its load.
"""

from __future__ import annotations

import json
import math

import pytest

from cceea.bench import SECTIONS, main


def medians(node, path=""):
    """Every (path, value) of a ``median`` key in a nested JSON structure."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "median":
                yield path, v
            else:
                yield from medians(v, f"{path}.{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from medians(v, f"{path}[{i}]")


def positive(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def run_bench(tmp_path, capsys, *extra):
    out = tmp_path / "b.json"
    code = main(["--quick", "--json", str(out), *extra])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(out.read_text()), captured.out


def test_quick_kernels_and_generation(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "3", "--sections", "kernels,generation")

    meta = data["meta"]
    assert set(meta["sections"]) == {"kernels", "generation"}
    assert meta["command"].startswith("python -m cceea.bench --quick")
    assert meta["date"] and meta["settings"]["reps"] == 3
    machine = meta["machine"]
    for key in ("platform", "cpu_model", "python", "numpy", "numba"):
        assert isinstance(machine[key], str) and machine[key]
    assert positive(machine["cores_logical"])

    figures = data["kernels"]["figures"]
    assert set(figures) == {"rollout", "G", "D", "D++"}
    for f in figures.values():
        for key in ("wrapper_us", "jitted_us"):
            assert positive(f[key]["median"]) and f[key]["reps"] == 3
        assert positive(f["first_call_s"])
    assert data["kernels"]["values"]["G"] > 0  # the timed trajectory scores

    for key in ("anchor", "paper"):
        g = data["generation"][key]
        assert positive(g["ms_per_generation"]["median"]) and g["ms_per_generation"]["reps"] == 3
        assert positive(g["champion_scoring_ms"]["median"])
        assert positive(g["target_ms"]) and isinstance(g["meets_target"], bool)
        assert g["config"]["teams_per_generation"] == 2 * g["config"]["pop_size"]
    assert data["generation"]["anchor"]["config"]["poi_radius"] == [3.0, 3.0]
    assert data["generation"]["paper"]["config"]["inference"] == "exact"
    anchor = data["generation"]["anchor"]
    assert positive(anchor["speedup_vs_python"])
    # The peer (1.0 s for 40 teams) evaluates half the teams per generation: the per-team ratio is twice as large.
    assert (anchor["python_s_per_generation"], anchor["python_teams_per_generation"]) == (1.0, 40)
    assert math.isclose(anchor["speedup_vs_python_per_team"], 2 * anchor["speedup_vs_python"])
    floor = anchor["floor"]
    assert set(floor["ops"]) == {"exp", "sqrt_div", "sqrt", "multiply_add"}
    assert math.isclose(floor["floor_ms"], sum(floor["parts_ms"].values()))
    assert 0 < floor["fraction_of_floor"] and all(positive(v) for v in floor["ns_per_op"].values())

    found = list(medians(data))
    assert len(found) >= 12 and all(positive(v) for _, v in found), found
    for title in ("1. Kernels", "2. One CCEA generation", "D++  jitted core", "(a) anchor", "(b) paper"):
        assert title in printed
    assert "wrote" in printed


@pytest.mark.slow
def test_quick_comparison_and_scaling_sections(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "2", "--sections", "parallel,overhead,scaling")
    par = data["parallel"]
    assert positive(par["speedup"]) and par["identical_results"] is True
    # Workers keep their populations: a generation sends kilobytes, not the 1.4 MB of genomes.
    assert 0 < par["bytes_sent_per_generation"] < 100_000
    ov = data["overhead"]
    assert math.isfinite(ov["overhead_pct"]) and positive(ov["dmcs_ms"]["median"])
    sc = data["scaling"]
    assert [p["rovers"] for p in sc["rovers"]] == [9, 18, 36, 72, 144, 288]
    assert [p["steps"] for p in sc["steps"]] == [15, 30, 60]
    assert positive(sc["rollout_72_ns_per_pair_step"]) and isinstance(sc["rollout_72_meets_target"], bool)
    assert all(positive(p["ns_per_pair_step"]) for p in sc["rovers"] + sc["pois"] + sc["types"] + sc["steps"])
    assert all(positive(v) for _, v in medians(data))
    for title in ("3. Parallel", "4. DMCS", "6. Scaling"):
        assert title in printed


@pytest.mark.slow
def test_quick_nuts_section(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "2", "--sections", "nuts")
    nuts = data["nuts"]
    assert (nuts["draws"], nuts["tune"], nuts["chains"]) == (200, 200, 2) and nuts["reduced_for_quick"]
    assert positive(nuts["first_refresh_s"]) and positive(nuts["refresh_s"]["median"])
    assert positive(nuts["exact_sample_team_us"]["median"])
    assert "5. DMCS NUTS refresh" in printed and "reduced for --quick" in printed


@pytest.mark.parametrize("argv", [
    ["--sections", "kernels,bogus"],
    ["--sections", ""],
    ["--reps", "0"],
    ["--reps", "many"],
    ["--seed", "-1"],
    ["--no-such-option"],
    ["--json", "/no/such/folder/b.json"],
])
def test_bad_options_exit_2_with_one_line(argv, tmp_path, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), captured.err
    assert captured.out == ""  # nothing was benchmarked


def test_sections_are_documented():
    import cceea.bench as bench

    for name in SECTIONS:
        assert f"``{name}``" in bench.__doc__


def test_floor_counts_the_anchor_generations_arithmetic():
    from cceea.bench.floor import generation_ops

    # 80 teams, 25 steps, 8 rovers, 10 POIs, 1 type (8 inputs), 10 hidden units.
    ops = generation_ops(80, 25, 8, 10, 1, 10)
    assert ops["sqrt_div"] == 80 * 25 * (8 * 10 + 28)  # every rover to every POI, every pair of rovers once
    assert ops["sqrt"] == 80 * 25 * 8 * 10  # the reward's rover-POI distance table
    assert ops["multiply_add"] == 80 * 25 * 8 * (8 * 10 + 20)
    assert ops["exp"] == 80 * 25 * 8 * 12  # 10 tanh and 2 sigmoid per rover and step
