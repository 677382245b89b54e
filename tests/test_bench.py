"""The benchmark command (cceea.bench): its row sets, units and the arithmetic between its figures, the JSON it
writes, and its bad options.

Never asserts a speed: timings depend on the machine and its load. The sections that take many seconds are
marked ``bench`` and left out of the default run (``pytest -m bench`` runs them).
"""

from __future__ import annotations

import json
import math

import pytest

from cceea.bench import SECTIONS, main
from cceea.bench.parallel import generation_breakdown, speedup_ceiling
from cceea.bench.scaling import fitted_exponent
from cceea.bench.throughput import LEARNER_CASES, PUBLIC_ANCHORS, case_config, generation_rates, table_throughput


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


def stats(node, path=""):
    """Every (path, statistic) of a nested JSON structure: the dicts that hold a median."""
    if isinstance(node, dict):
        if "median" in node:
            yield path, node
            return
        for k, v in node.items():
            yield from stats(v, f"{path}.{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from stats(v, f"{path}[{i}]")


def table_rows(section: str, figures: dict, printed: str) -> list[tuple[str, ...]]:
    """The rows of one section's table (figure, median, min..max, unit, n, target, note), checked to be the
    table the command printed."""
    from cceea.bench.cli import _BENCHES

    table = _BENCHES[section][1](figures)
    assert table.render() in printed
    return table.rows


def test_quick_kernels_and_generation(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "3", "--sections", "kernels,generation")

    meta = data["meta"]
    assert meta["sections"] == ["kernels", "generation"] and meta["settings"]["reps"] == 3
    assert meta["command"] == f"python -m cceea.bench --quick --json {tmp_path / 'b.json'} --reps 3 --sections " \
                              "kernels,generation"

    # The row set: one wrapper and one jitted row per kernel, in this order, the two stream generators and the
    # values on the trajectory.
    rows = table_rows("kernels", data["kernels"], printed)
    kernels = ("rollout", "G", "D", "D++")
    assert [r[0] for r in rows] == [f"{k}  {w}" for k in kernels for w in ("checked wrapper", "jitted core")] + [
        "stream generator  cceea.loop.streams.generator", "stream generator  numpy default_rng(SeedSequence)",
        "values on this trajectory"]
    assert set(data["kernels"]["streams"]) == {"run_us", "numpy_us"}
    assert set(data["kernels"]["figures"]) == set(kernels)
    # Units: a key says its unit, the statistic carries the same one, and the table prints it.
    for path, st in stats(data):
        unit = path.rsplit(".", 1)[-1].split("_")  # wrapper_us, ms_per_generation, champion_scoring_ms
        assert st["unit"] in (unit[0], unit[-1]) and st["unit"] in ("us", "ms", "s"), path
        assert st["min"] <= st["median"] <= st["max"] and st["reps"] == 3, path
    assert all(r[3] == "us" and r[4] == "3" for r in rows[:-1])
    for k in kernels:  # the validation figure is the wrapper's median less the core's (a sign either way)
        f = data["kernels"]["figures"][k]
        assert math.isclose(f["validation_us"], f["wrapper_us"]["median"] - f["jitted_us"]["median"])

    # The ratios to the Python peer: per generation from the measured median, per team twice that.
    anchor = data["generation"]["anchor"]
    assert math.isclose(anchor["speedup_vs_python"], 1000 * anchor["python_s_per_generation"]
                        / anchor["ms_per_generation"]["median"])
    assert math.isclose(anchor["speedup_vs_python_per_team"], 2 * anchor["speedup_vs_python"])
    assert anchor["meets_target"] == (anchor["ms_per_generation"]["median"] <= anchor["target_ms"])
    for key in ("anchor", "paper"):
        g = data["generation"][key]
        teams = g["config"]["teams_per_generation"]
        assert teams == 2 * g["config"]["pop_size"]
        assert math.isclose(g["us_per_team"], 1000 * g["ms_per_generation"]["median"] / teams)
    # Without --peer the ratio divides by the stored figure, labelled as such.
    assert data["generation"]["peer"]["source"] == "stored" and anchor["peer_measured"] is False
    assert anchor["python_source"].startswith("stored figure, not measured in this run")
    # Each configuration as a cceea run counts it: its medians, per team, and the ratio the target judges.
    for key in ("anchor", "anchor_fast", "paper", "paper_fast"):
        g = data["generation"][key]
        rc = g["run_counted"]
        assert rc["ms_per_generation"]["reps"] == 3 and rc["generations"]["range"] == [2, 4]
        assert math.isclose(rc["us_per_team"], 1000 * rc["ms_per_generation"]["median"]
                            / g["config"]["teams_per_generation"])
        assert math.isclose(rc["over_inner_loop"], rc["ms_per_generation"]["median"]
                            / g["ms_per_generation"]["median"])
    rc = anchor["run_counted"]
    assert math.isclose(rc["speedup_vs_python_per_team"], 1e6 * anchor["python_s_per_generation"]
                        / anchor["python_teams_per_generation"] / rc["us_per_team"])
    assert rc["meets_speedup_target"] == (rc["speedup_vs_python_per_team"] >= 1000)
    floor = anchor["floor"]
    assert set(floor["ops"]) == {"exp", "sqrt_div", "sqrt", "multiply_add"}
    assert math.isclose(floor["floor_ms"], sum(floor["parts_ms"].values()))
    assert 0 < floor["fraction_of_floor"]
    generation = table_rows("generation", data["generation"], printed)
    assert [r[0] for r in generation if r[0].startswith("(")] == [
        "(a) anchor: 8 rovers, 10 POIs, 1 type, pop 40, D++ standard", "(a) anchor, fast",
        "(b) paper: 18 rovers, 10 POIs, 3 types, pop 50, D++ DMCS exact", "(b) paper, fast"]
    for key in ("anchor", "paper"):  # exact and fast side by side, the ratio from the two medians
        exact, fast = data["generation"][key], data["generation"][f"{key}_fast"]
        assert exact["precision"] == "exact" and fast["precision"] == "fast"
        assert math.isclose(fast["exact_over_fast"],
                            exact["ms_per_generation"]["median"] / fast["ms_per_generation"]["median"])
    fast_floor = data["generation"]["anchor_fast"]["floor"]
    assert fast_floor["precision"] == "fast" and fast_floor["ns_per_op"] == floor["ns_per_op"]
    assert math.isclose(fast_floor["parts_ms"]["exp"], floor["parts_ms"]["exp"] * floor["ns_per_op"]["exp_fast"]
                        / floor["ns_per_op"]["exp"])
    assert printed.rstrip().splitlines()[-1].startswith(f"wrote {tmp_path / 'b.json'}")


@pytest.mark.bench
def test_quick_comparison_and_scaling_sections(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "2", "--sections", "parallel,overhead,scaling")
    par = data["parallel"]
    assert positive(par["speedup"]) and par["identical_results"] is True
    assert positive(par["fast"]["speedup"]) and par["fast"]["identical_results"] is True
    for p in (par, par["fast"]):  # the median of 5 paired measurements, and where the pooled time went
        assert p["measurements"] == 5 and len(p["speedup_each"]) == 5
        assert p["speedup"] == sorted(p["speedup_each"])[2]
        assert p["serial_ms"]["reps"] == p["pooled_ms"]["reps"] == 5 * 2
        assert 0 < p["pooled_breakdown"]["parent_team_share"] < 1 and positive(p["speedup_ceiling"])
        assert p["serial_breakdown"]["parent_wait_ms"] is None and positive(p["pooled_breakdown"]["worker_busy_ms"])
        two = p["two_runs_at_once"]  # the machine's own two-run throughput, paired 5 times
        assert len(two["throughput_each"]) == 5 and two["throughput"] == sorted(two["throughput_each"])[2]
        assert all(math.isclose(r, 2 * a / b) for r, a, b in zip(two["throughput_each"], two["alone_s"],
                                                                 two["pair_slower_s"], strict=True))
    # Workers keep their populations: a generation sends kilobytes, not the 1.4 MB of genomes.
    assert 0 < par["bytes_sent_per_generation"] < 100_000
    ov = data["overhead"]
    assert math.isfinite(ov["overhead_pct"]) and positive(ov["dmcs_ms"]["median"])
    sc = data["scaling"]
    assert [p["rovers"] for p in sc["rovers"]] == [9, 18, 27, 36, 54, 72, 81]
    assert [p["steps"] for p in sc["steps"]] == [15, 30, 60]
    assert all(p["ms_per_generation"]["reps"] == p["fast"]["ms_per_generation"]["reps"] == 3
               for p in sc["rovers"] + sc["steps"])
    for precision in ("exact", "fast"):  # each axis's exponent is the fit to its own medians
        for axis in ("rovers", "pois", "types", "steps"):
            pts = sc[axis]
            ms = [(p if precision == "exact" else p["fast"])["ms_per_generation"]["median"] for p in pts]
            assert math.isclose(sc["exponents"][precision][axis], fitted_exponent([p[axis] for p in pts], ms))
    assert positive(sc["rollout_72_ns_per_pair_step"]) and isinstance(sc["rollout_72_meets_target"], bool)
    assert all(positive(p["ns_per_pair_step"]) for p in sc["rovers"] + sc["pois"] + sc["types"] + sc["steps"])
    assert all(positive(v) for _, v in medians(data))
    for title in ("3. Parallel", "4. DMCS", "6. Scaling"):
        assert title in printed


@pytest.mark.bench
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


def test_fitted_exponent_is_the_power_of_a_power_law():
    sizes = [9, 18, 27, 36, 54, 81]
    assert math.isclose(fitted_exponent(sizes, [3.0 * n ** 1.7 for n in sizes]), 1.7)
    assert math.isclose(fitted_exponent([10, 20, 40], [5.0, 5.0, 5.0]), 0.0, abs_tol=1e-12)
    # Noisy points: the least-squares slope of log time against log size, not the end points' ratio.
    times = [1.0, 2.5, 3.0, 9.0]
    x, y = [math.log(v) for v in (1, 2, 3, 4)], [math.log(v) for v in times]
    mx, my = sum(x) / 4, sum(y) / 4
    slope = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True)) / sum((a - mx) ** 2 for a in x)
    assert math.isclose(fitted_exponent([1, 2, 3, 4], times), slope)
    assert fitted_exponent([18, 18], [1.0, 2.0]) is None  # one size: no slope
    with pytest.raises(ValueError, match="positive and finite"):
        fitted_exponent([1, 2], [1.0, 0.0])
    with pytest.raises(ValueError, match="one length"):
        fitted_exponent([1, 2, 3], [1.0, 2.0])


def test_generation_rates_count_steps_as_a_run_does():
    # 4 generations of 80 episodes of 25 steps (cumulative columns, as progress.csv has them), 8 rovers.
    episodes = [80, 160, 240, 320]
    env_steps = [25 * e for e in episodes]
    seconds = [0.5, 0.010, 0.020, 0.008]
    r = generation_rates(env_steps, episodes, seconds, [1, 3], rovers=8)
    assert r["env_steps_per_s"]["median"] == pytest.approx(2000 / 0.010)
    assert (r["env_steps_per_s"]["min"], r["env_steps_per_s"]["max"]) == pytest.approx((2000 / 0.020, 2000 / 0.008))
    assert r["agent_steps_per_s"]["median"] == pytest.approx(8 * 2000 / 0.010)
    assert r["episodes_per_s"]["median"] == pytest.approx(8000) and r["env_steps_per_s"]["reps"] == 3
    assert r["ms_per_generation"]["median"] == pytest.approx(10.0)
    assert r["episodes_per_generation"] == 80 and r["env_steps_per_generation"] == 2000
    first = generation_rates(env_steps, episodes, seconds, [0, 0], rovers=8)  # generation 0 grows from 0
    assert first["env_steps_per_s"]["median"] == pytest.approx(2000 / 0.5)
    with pytest.raises(ValueError, match="not within the run's 4 generations"):
        generation_rates(env_steps, episodes, seconds, [2, 4], rovers=8)


def test_throughput_cases_play_as_many_episodes_as_the_ga():
    assert [c[0] for c in LEARNER_CASES] == ["ga", "snes", "openai_es", "pgpe", "cma", "pg reinforce", "pg ppo"]
    for size, candidates, rovers in (("anchor", 80, 8), ("paper", 100, 18)):
        for precision in ("exact", "fast"):
            cfgs = {label: case_config(size, label, precision) for label, _, _ in LEARNER_CASES}
            assert all(c["kernel"]["precision"] == precision and c["domain"]["rovers"] == rovers
                       for c in cfgs.values())
            assert 2 * cfgs["ga"]["learner"]["ga"]["pop_size"] == candidates
            for es in ("snes", "openai_es", "pgpe"):
                assert cfgs[es]["learner"]["name"] == es and cfgs[es]["learner"][es]["popsize"] == candidates
            assert cfgs["pg ppo"]["learner"]["pg"]["algorithm"] == "ppo"
            assert cfgs["pg reinforce"]["learner"]["pg"]["algorithm"] == "reinforce"
    with pytest.raises(ValueError, match="unknown learner case 'sgd'"):
        case_config("paper", "sgd", "exact")


def test_throughput_table_quotes_the_public_anchors_with_their_sources():
    fig = generation_rates([2000, 4000], [80, 160], [0.01, 0.02], [0, 1], rovers=8)
    fig.update(rovers=8, steps=25)
    r = {"cases": {"anchor": {"ga": {"exact": fig}}}, "public_anchors": [dict(a) for a in PUBLIC_ANCHORS]}
    rows = table_throughput(r).rows
    assert [row[0] for row in rows[:3]] == ["public: VMAS simple_spread (3 agents), CPU",
                                            "public: MPE simple_spread (3 agents), CPU",
                                            "public: PufferLib Ocean (C environments)"]
    assert [row[1] for row in rows[:3]] == ["15535", "2891", "1000000"]
    assert "VectorizedMultiAgentSimulator" in rows[0][6] and "puffer.ai" in rows[2][6]
    assert rows[3][0] == "anchor (8 rovers, 25 steps), ga, exact" and rows[3][1] == "150000"
    assert "agent steps 1200k/s" in rows[3][6]


def test_generation_breakdown_splits_a_pooled_generation():
    serial = generation_breakdown(0.050, {"map_s": 0.048, "breed_s": 0.002, "parent_s": None, "worker_s": [],
                                          "teams": [100]})
    assert serial["rest_ms"] == pytest.approx(2.0) and serial["parent_chunk_ms"] == pytest.approx(46.0)
    assert serial["us_per_team_parent"] == pytest.approx(460.0) and serial["parent_wait_ms"] is None
    # Teams split perfectly: rest 2 + breeding 2 stay, 46 ms of teams halve: 50 / 27.
    assert speedup_ceiling(serial, 2) == pytest.approx(50 / 27)
    pooled = generation_breakdown(0.030, {"map_s": 0.028, "breed_s": 0.002, "parent_s": 0.025,
                                          "worker_s": [0.026], "teams": [45, 55]})
    assert pooled["rest_ms"] == pytest.approx(2.0) and pooled["parent_wait_ms"] == pytest.approx(3.0)
    assert pooled["parent_chunk_ms"] == pytest.approx(23.0) and pooled["parent_team_share"] == pytest.approx(0.45)
    assert pooled["worker_busy_ms"] == pytest.approx(26.0) and pooled["worker_idle_ms"] == pytest.approx(4.0)
    assert pooled["us_per_team_parent"] == pytest.approx(23000 / 45)
    assert pooled["us_per_team_worker"] == pytest.approx(24000 / 55)
    # A pooled record without the parent's busy time (no balancing reported) is not read as a serial one.
    unknown = generation_breakdown(0.030, {"map_s": 0.028, "breed_s": 0.002, "parent_s": None,
                                           "worker_s": [0.026], "teams": [45, 55]})
    assert unknown["parent_chunk_ms"] is None and unknown["parent_wait_ms"] is None
    assert unknown["worker_busy_ms"] == pytest.approx(26.0) and unknown["parent_team_share"] == pytest.approx(0.45)


@pytest.mark.bench
def test_quick_throughput_section(tmp_path, capsys):
    data, printed = run_bench(tmp_path, capsys, "--reps", "2", "--sections", "throughput")
    cases = data["throughput"]["cases"]
    assert set(cases) == {"anchor", "paper"}
    for size, rovers in (("anchor", 8), ("paper", 18)):
        assert set(cases[size]) == {c[0] for c in LEARNER_CASES}
        for precisions in cases[size].values():
            assert set(precisions) == {"exact", "fast"}
            for f in precisions.values():
                assert f["rovers"] == rovers and f["env_steps_per_s"]["reps"] == 2
                assert math.isclose(f["agent_steps_per_s"]["median"], rovers * f["env_steps_per_s"]["median"])
                assert f["env_steps_per_generation"] == f["steps"] * f["episodes_per_generation"]
    assert cases["paper"]["pg ppo"]["exact"]["episodes_per_generation"] == 10
    assert cases["anchor"]["snes"]["fast"]["episodes_per_generation"] == 80
    assert "9. Throughput" in printed and "puffer.ai" in printed


def _payload(command: str, ga_seconds: list[float], exponent: float) -> dict:
    """A bench.json with a throughput and a scaling section of known figures (the rest left out)."""
    fig = generation_rates([2000 * (g + 1) for g in range(3)], [80 * (g + 1) for g in range(3)], ga_seconds,
                           [0, 2], rovers=8)
    fig.update(rovers=8, steps=25)
    points = [{"rovers": n, "pois": 10, "types": 3, "steps": 30, "ns_per_pair_step": 10.0,
               "ms_per_generation": {"median": float(n)}, "fast": {"ms_per_generation": {"median": n / 2}}}
              for n in (9, 18)]
    machine = {"git_commit": "abcdef0123", "cpu_model": "AMD EPYC", "cores_usable": 2, "python": "3.11.7",
               "numpy": "2.4.6", "numba": "0.65.1", "loadavg_start": [1.0, 1.5, 2.0], "loadavg_end": [1.25, 1.5, 2.0]}
    return {"meta": {"command": command, "date": "2026-12-20T20:00:00+00:00", "machine": machine},
            "throughput": {"cases": {"anchor": {"ga": {"exact": fig, "fast": fig}}},
                           "public_anchors": [dict(a) for a in PUBLIC_ANCHORS]},
            "scaling": {"rovers": points, "pois": points[:1], "types": points[:1], "steps": points[:1],
                        "exponents": {"exact": {"rovers": exponent, "pois": None, "types": None, "steps": None},
                                      "fast": {"rovers": exponent, "pois": None, "types": None, "steps": None}}}}


def test_summary_gives_the_median_and_range_over_runs(tmp_path, capsys):
    from cceea.bench.summary import across, main

    runs = [_payload("python -m cceea.bench one", [0.010] * 3, 1.0),
            _payload("python -m cceea.bench two", [0.020] * 3, 2.0),
            _payload("python -m cceea.bench three", [0.040] * 3, 1.5)]
    assert across(runs, lambda p: p["scaling"]["exponents"]["exact"]["rovers"]) == "1.50 (1.00–2.00)"
    assert across(runs[:1], lambda p: p["scaling"]["exponents"]["exact"]["rovers"]) == "1.00"
    assert across(runs, lambda p: p["parallel"]["speedup"]) == "-"  # no run has the section
    files = []
    for i, run in enumerate(runs):
        files.append(tmp_path / f"b{i}.json")
        files[-1].write_text(json.dumps(run))
    assert main([str(f) for f in files]) == 0
    out = capsys.readouterr().out
    assert "- `python -m cceea.bench two` on 2026-12-20T20:00:00+00:00, commit abcdef0" in out
    assert "`/proc/loadavg` 1.00 1.50 2.00 at the start, 1.25 1.50 2.00 at the end" in out
    # Environment steps a second: 2000 a generation in 10, 20 and 40 ms; agent steps 8 times that.
    assert "| anchor (8 rovers, 25 steps) | ga | 100 (50.0–200) | 100 (50.0–200) | 800 (400–1600) |" in out
    assert "| rovers: exponent b | | | | | 1.50 (1.00–2.00) | 1.50 (1.00–2.00) | |" in out
    assert "https://puffer.ai/blog.html" in out and "| (b) 2 workers against 1, median of 5 paired " \
                                                    "measurements | - | - | ≥ 1.8× |" in out


@pytest.mark.parametrize("content, message", [
    ("not json", "not a readable JSON file"),
    ('{"kernels": {}}', "not a bench.json (no 'meta')"),
])
def test_summary_bad_file_is_one_line_and_status_2(tmp_path, capsys, content, message):
    from cceea.bench.summary import main

    f = tmp_path / "b.json"
    f.write_text(content)
    assert main([str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {f}: {message}")


def test_summary_parallel_table_reads_both_precisions():
    from cceea.bench.summary import PARALLEL_ROWS, parallel_table

    assert parallel_table([{"meta": {}}]) == ""  # no run has the section
    runs = [{"parallel": {"speedup": x, "pooled_breakdown": {"parent_team_share": 0.4},
                          "fast": {"speedup": x / 2, "bytes_sent_per_generation": 10700}}} for x in (1.2, 1.6)]
    rows = parallel_table(runs).splitlines()
    assert len(rows) == 2 + len(PARALLEL_ROWS)
    assert "| speedup, median of 5 paired measurements | 1.40 (1.20–1.60) | 0.700 (0.600–0.800) |" in rows
    assert "| pooled: the parent's share of the teams, % | 40.0 (40.0–40.0) | - |" in rows
    assert "| sent to the worker a generation, kB | - | 10.7 (10.7–10.7) |" in rows


def test_ppos_arithmetic_floor_counts_every_exp_and_multiply_add_of_its_update():
    """Section pg's floor of PPO's update: per sample and pass the ratio's exp and the backward pass; after the
    first minibatch (the recorded forward pass) the forward pass's H + 2 exp and its multiply-adds again."""
    import numpy as np

    from cceea.bench.pg import _pg_config, ppo_update_floor

    cfg = _pg_config("ppo")
    o, d, hidden = cfg["learner"]["pg"], cfg["domain"], cfg["policy"]["hidden"]
    width = 4 + 4 * d["types"]
    samples = o["episodes_per_update"] * d["steps"]
    batches = [len(b) for _ in range(o["epochs"]) for b in np.array_split(np.arange(samples), o["minibatches"])]
    exps = madds = 0
    for k, m in enumerate(batches):
        exps += d["rovers"] * m * (1 + (0 if k == 0 else hidden + 2))
        madds += d["rovers"] * m * (width * hidden + 4 * hidden + (0 if k == 0 else width * hidden + 2 * hidden))
    floor = ppo_update_floor(cfg, {"exp": 2.0, "multiply_add": 0.5})
    assert (floor["exp"], floor["multiply_add"]) == (exps, madds)
    assert floor["ms"] == pytest.approx((2.0 * exps + 0.5 * madds) / 1e6)


def test_ppos_floor_under_fast_prices_its_exp_at_exp_fast():
    from cceea.bench.pg import _pg_config, ppo_update_floor

    costs = {"exp": 2.0, "exp_fast": 0.25, "multiply_add": 0.5}
    exact, fast = (ppo_update_floor(_pg_config("ppo", f"kernel.precision={p}"), costs) for p in ("exact", "fast"))
    assert (fast["exp"], fast["multiply_add"]) == (exact["exp"], exact["multiply_add"])
    assert fast["exp_ns"] == 0.25 and fast["precision"] == "fast"
    assert fast["ms"] == pytest.approx((0.25 * fast["exp"] + 0.5 * fast["multiply_add"]) / 1e6)


def test_summary_reads_pgs_section_under_both_precisions():
    from cceea.bench.summary import current_figures

    def payload(rate: float) -> dict:
        return {"pg": {"run_counted": {"episodes_per_s": rate}, "run_counted_fast": {"episodes_per_s": 2 * rate},
                       "paired": {"ppo": {"update_share": 0.6}, "ppo_fast": {"update_share": 0.5}},
                       "ppo_floor": {"share": 0.55}, "ppo_fast_floor": {"share": 0.45}}}

    rows = current_figures([payload(1000.0), payload(3000.0)]).splitlines()
    assert ("| pg REINFORCE at paper size as a `cceea run` counts it, episodes/s (section `pg`, uniform D++) | "
            "2000 (1000–3000) | 4000 (2000–6000) | ≥ 4500 |") in rows
    assert "| pg PPO: the update's share of an iteration (paired), % | 60.0 (60.0–60.0) | 50.0 (50.0–50.0) | ≤ 35 |" \
        in rows
    assert "| pg PPO: the share at the update's arithmetic floor, % | 55.0 (55.0–55.0) | 45.0 (45.0–45.0) | |" in rows
