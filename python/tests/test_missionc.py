"""The Python package against the command line it wraps and against facts
of the missions it runs. MISSIONC_BIN names a missionc binary to compare
with (.ci/run sets it); without it those comparisons are skipped."""

import json
import os
import pathlib
import re
import subprocess
import xml.etree.ElementTree as ET

import pytest

import missionc

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
CASE = EXAMPLES / "case_study.mission"
BIN = os.environ.get("MISSIONC_BIN")

SMALL = """mission small;
region a = box [0, 0] .. [1, 1];
region b = box [1, 0] .. [2, 1];
region c = box [2, 0] .. [3, 1];
label goal = c;
adjacency auto;
dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 30; gain = 10; }
agent r { dynamics d; start a; hard: G true; soft: F <= 5 goal; }
simulation { dt = 0.005; horizon = 10; }
"""


def cli(*args):
    """The binary's (exit code, stdout, stderr)."""
    if not BIN:
        pytest.skip("MISSIONC_BIN is not set")
    p = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def test_a_clean_mission_has_no_diagnostics():
    assert missionc.check(CASE) == []
    assert missionc.check(SMALL) == []


def test_errors_are_diagnostics_with_positions():
    text = SMALL.replace("start a;", "start nowhere;")
    diags = missionc.check(text)
    d = next(d for d in diags if d.is_error)
    line = text.splitlines()[d.line - 1]
    assert "nowhere" in line[d.column - 1 : d.end_column - 1]
    assert d.rendered and d.code in d.rendered


def test_an_error_raises_mission_error_with_the_diagnostics():
    with pytest.raises(missionc.MissionError) as e:
        missionc.plan("mission broken;\nregion a = box [0, 0] .. [1, 1]\n")
    assert e.value.exit_code == 1
    assert e.value.diagnostics and all(d.code.startswith("M") for d in e.value.diagnostics)


def test_a_bad_argument_is_a_value_error():
    with pytest.raises(ValueError):
        missionc.plan(SMALL, search="fastest")
    with pytest.raises(ValueError, match="agent"):
        missionc.plan(SMALL, agent="nobody")


def test_a_path_is_read_as_a_file_and_other_text_as_a_mission():
    # The same mission from a path, from a str path and from its text.
    by_path = missionc.plan(CASE)
    by_str = missionc.plan(str(CASE))
    by_text = missionc.plan(CASE.read_text())
    strip = lambda p: [{k: v for k, v in a.items() if k != "stats"} for a in p["agents"]]
    assert strip(by_path) == strip(by_str) == strip(by_text)


def test_plan_costs_are_consistent_and_end_at_the_goal():
    p = missionc.plan(SMALL)
    (a,) = p["agents"]
    assert a["feasible"] and a["agent"] == "r"
    assert a["run"][0]["region"] == "a" and a["run"][-1]["region"] == "c"
    times = [s["time"] for s in a["run"]]
    assert times == sorted(times)
    # Two unit cells under gain 10: the deadline of 5 is met.
    assert a["dd"] == 0.0 and a["dc"] == 0.0
    assert a["dh"] == pytest.approx(a["h"] * a["dc"] + (1 - a["h"]) * a["dd"])


def test_h_changes_the_weighting_as_the_command_line_does():
    for h in (0.0, 1.0):
        for a in missionc.plan(CASE, h=h)["agents"]:
            assert a["h"] == h
            assert a["dh"] == pytest.approx(h * a["dc"] + (1 - h) * a["dd"], abs=1e-9)


def test_plan_equals_the_binary():
    code, out, _ = cli("plan", CASE, "--format", "json")
    assert code == 0
    ours = missionc.plan(CASE)
    theirs = json.loads(out)
    drop = lambda p: [{k: v for k, v in a.items() if k != "stats"} for a in p["agents"]]
    assert drop(ours) == drop(theirs)


def test_compile_emits_the_tahd_and_uppaal():
    t = missionc.compile(SMALL, emit="tahd", agent="r")
    assert isinstance(t, dict)
    xml = missionc.compile(SMALL, emit="tahd", agent="r", format="uppaal")
    root = ET.fromstring(re.sub(r"<!DOCTYPE[^>]*>", "", xml))
    assert root.tag == "nta" and root.findall(".//location")


def test_compile_equals_the_binary():
    code, out, _ = cli("compile", CASE, "--emit", "tahd", "--agent", "ag1", "--format", "json")
    assert code == 0
    assert missionc.compile(CASE, emit="tahd", agent="ag1") == json.loads(out)


def test_simulate_returns_the_trace_as_lists():
    t = missionc.simulate(SMALL)
    (a,) = t["agents"]
    assert a["done"] and a["visited"][-1]["region"] == "c"
    ts = [s["t"] for s in a["samples"]]
    assert ts == sorted(ts) and ts[0] == 0.0
    assert all(len(s["x"]) == 2 for s in a["samples"])
    # The last sample is inside c = [2, 3] x [0, 1].
    x, y = a["samples"][-1]["x"]
    assert 2 <= x <= 3 and 0 <= y <= 1


def test_simulate_equals_the_binary():
    code, out, _ = cli("simulate", CASE, "--format", "json")
    assert code == 0
    assert missionc.simulate(CASE) == json.loads(out)


def test_an_unfinished_run_raises_with_the_trace():
    late = SMALL.replace("horizon = 10", "horizon = 0.05")
    with pytest.raises(missionc.MissionError) as e:
        missionc.simulate(late)
    assert e.value.exit_code == 1
    assert e.value.output["agents"][0]["done"] is False
    assert any("did not complete" in d.message for d in e.value.diagnostics)


def test_verify_proves_the_small_mission_with_the_shield():
    r = missionc.verify(SMALL, with_shield=True)
    assert r["exit"] == 0 and r["model"] == "kappa_and_shield"
    (a,) = r["agents"]
    assert a["agent"] == "r" and a["search_runs"] > 0
    assert all(c["status"] == "proved" for c in a["checks"])
    # --all adds the transitions off the plan: at least as many checks.
    everything = missionc.verify(SMALL, with_shield=True, all=True, timeout_ms=5000, dt=0.005)
    (b,) = everything["agents"]
    assert len(b["checks"]) >= len(a["checks"]) and b["dt"] == 0.005
    assert all(c["status"] == "proved" for c in b["checks"])


def test_verify_raises_for_a_counterexample_that_the_runtime_replays():
    # No human block: the human has the plant's authority (30) against a
    # controller of gain 10, and kappa alone lets it push the agent out of
    # every region at the workspace's edge, 0.5 from the start's centre:
    # 30 - 10 * 0.5 > 0 pushes outwards.
    with pytest.raises(missionc.MissionError) as e:
        missionc.verify(SMALL)
    assert e.value.exit_code == 3
    report = e.value.output
    assert report["exit"] == 3
    runs = [c for c in report["agents"][0]["checks"] if c["check"] == "human_run"]
    assert runs and runs[0]["status"] == "counterexample"
    broken = runs[0]["counterexample"]["runtime"]
    assert broken["kind"] == "left_regions"
    # It broke on the edge of the workspace's box [0, 3] x [0, 1], where
    # the path first leaves it.
    x, y = broken["x"]
    eps = 1e-6
    assert x <= eps or x >= 3 - eps or y <= eps or y >= 1 - eps
    assert any(d.code == "M0605" for d in e.value.diagnostics)


def test_verify_returns_an_inconclusive_report_unless_strict():
    # Without the search and with one sample of bounded model checking,
    # the steps kappa alone cannot prove stay unknown: exit 4, returned.
    unknown = missionc.verify(SMALL, no_search=True, budget_ms=1)
    assert unknown["exit"] == 4
    assert any(c["status"] == "unknown" for c in unknown["agents"][0]["checks"])
    assert not any(c["status"] == "counterexample" for c in unknown["agents"][0]["checks"])
    with pytest.raises(missionc.MissionError) as e:
        missionc.verify(SMALL, no_search=True, budget_ms=1, strict=True)
    assert e.value.exit_code == 4 and e.value.output["exit"] == 4


def test_learn_moves_h_towards_the_followed_run():
    # The case study: the human takes agent 1 through the yellow shortcut r5,
    # which only h = 1 (deadlines over yellow) explains; the clean way r3 is
    # what h = 0.5 already plans.
    shortcut = missionc.learn(CASE, agent="ag1", followed=["r1", "r2", "r5"])
    assert shortcut["previous_h"] == 0.5 and shortcut["h"] == 1.0
    assert [s["region"] for s in shortcut["followed"]] == ["r1", "r2", "r5"]
    clean = missionc.learn(CASE, agent="ag1", followed=["r1", "r2", "r3"])
    assert clean["h"] == 0.5


def test_the_readme_example_runs(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(ROOT)
    for b in blocks:
        exec(compile(b, "README.md", "exec"), {})


def test_a_text_past_the_file_limit_is_a_diagnostic_not_a_parse():
    diags = missionc.check("/" * (16 * 1024 * 1024 + 1))
    assert [d.code for d in diags] == ["M0501"]


def test_names_that_look_like_flags_stay_names(tmp_path):
    # An agent called `--help` is an unknown agent, not a request for help;
    # a file whose name starts with `-` is a file.
    with pytest.raises(ValueError, match="no agent"):
        missionc.plan(SMALL, agent="--help")
    f = tmp_path / "-small.mission"
    f.write_text(SMALL)
    assert missionc.plan(f)["agents"][0]["feasible"]


def test_a_missing_file_is_named_as_missing():
    with pytest.raises(ValueError, match="cannot read"):
        missionc.plan("no/such/file.mission")



def test_check_of_a_directory_checks_the_missions_below_it(tmp_path):
    (tmp_path / "good.mission").write_text(SMALL)
    (tmp_path / "bad.mission").write_text(SMALL.replace("start a;", "start nowhere;"))
    diags = missionc.check(str(tmp_path))
    assert diags and {d.file.rsplit("/", 1)[-1] for d in diags} == {"bad.mission"}


def test_check_of_a_directory_without_missions_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="no `.mission` files"):
        missionc.check(str(tmp_path))


def test_calls_from_threads_run_at_once_and_each_gives_its_own_answer():
    """No lock serialises calls: eight threads plan and check together, and
    each gets what the same call gives alone (its diagnostics, not another
    call's; its plan, not another mission's)."""
    from concurrent.futures import ThreadPoolExecutor

    broken = "mission m;\nregion a = box [0, 0] .. [1, 1];\nagent x { start b; }\n"

    def plan_small(h):
        return [{k: v for k, v in a.items() if k != "stats"} for a in missionc.plan(SMALL, h=h)["agents"]]

    def check_broken(_):
        return [(d.code, d.line, d.column) for d in missionc.check(broken)]

    jobs = [(plan_small, 0.1), (check_broken, 0), (plan_small, 0.9), (check_broken, 1)] * 2
    alone = [f(x) for f, x in jobs]
    with ThreadPoolExecutor(max_workers=8) as pool:
        together = list(pool.map(lambda j: j[0](j[1]), jobs))
    assert together == alone
    assert ("M0203", 3, 17) in alone[1]
    assert alone[0][0]["feasible"]
