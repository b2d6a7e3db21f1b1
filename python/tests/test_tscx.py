"""The tscx Python package on the repository's fixtures: drives as files and as frames,
the same events as `tscx monitor` writes, the checker's findings, the formulas, and
errors with the command line's messages. Run from the repository's root:
`python3 -m pytest python/tests` (set TSCX to a tscx binary to compare with it).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pyarrow as pa
import pyarrow.csv as pacsv
import pytest

import tscx

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "examples" / "overtaking.tsc"
NOMINAL = ROOT / "tests" / "fixtures" / "overtaking-nominal.jsonl"
CSV = ROOT / "tests" / "fixtures" / "highway_overtake_20hz.csv"
CSV_MAP = ROOT / "examples" / "highway-env.toml"
BAG = ROOT / "tests" / "fixtures" / "ros2" / "highway_overtake.mcap"
BAG_MAP = ROOT / "tests" / "fixtures" / "ros2" / "highway-env.toml"


def essentials(rows: List[Dict[str, Any]]) -> List[tuple]:
    return [(r["event"], r["t"], r.get("explanation"), r.get("kind"), r.get("manoeuvre")) for r in rows]


def cli_events(*args: str) -> List[Dict[str, Any]]:
    binary = os.environ.get("TSCX")
    if not binary:
        pytest.skip("set TSCX to a tscx binary to compare with the command line")
    r = subprocess.run([binary, "monitor", *args, "--format", "jsonl"], capture_output=True, text=True, check=True)
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    for row in rows:
        if row["event"] != "outcome":
            row.pop("kind", None)
    return rows


def test_a_drive_gives_the_events_of_the_command_line() -> None:
    table = tscx.Monitor(SPEC).run(NOMINAL)
    assert isinstance(table, pa.Table)
    assert table.schema.field("lead_time").type == pa.float64()
    rows = table.to_pylist()
    for r in rows:
        if r["event"] != "outcome":
            r["kind"] = None
    assert rows[0]["event"] == "enter" and rows[0]["explanation"] == "approaching"
    assert dict(rows[0]["binding"]) == {"other": "van", "lane": "road"}
    assert essentials(rows) == essentials(cli_events(str(SPEC), "--input", str(NOMINAL)))


def test_csv_and_bag_through_their_mappings_agree() -> None:
    from_csv = tscx.Monitor(SPEC, map=CSV_MAP).run(CSV).to_pylist()
    from_bag = tscx.Monitor(SPEC, map=BAG_MAP).run(BAG).to_pylist()
    assert any(r["event"] == "outcome" for r in from_csv)
    assert essentials(from_csv) == essentials(from_bag)


def test_frames_as_dicts_and_as_a_table_are_the_files_events() -> None:
    m = tscx.Monitor(SPEC)
    frames = [json.loads(line) for line in NOMINAL.read_text().splitlines()]
    assert essentials(m.run_frames(frames).to_pylist()) == essentials(m.run(NOMINAL).to_pylist())
    c = tscx.Monitor(SPEC, map=CSV_MAP)
    table = pacsv.read_csv(CSV)
    assert essentials(c.run_frames(table).to_pylist()) == essentials(c.run(CSV).to_pylist())


def test_options_change_what_is_monitored() -> None:
    base = tscx.Monitor(SPEC).run(NOMINAL).to_pylist()
    near = tscx.Monitor(SPEC, params={"safe_dist": 5}, debounce=0.5).run(NOMINAL).to_pylist()
    assert essentials(base) != essentials(near)
    assert tscx.Monitor("builtin:overtaking").explanations == ["approaching", "closing_gap", "lane_change", "overtaking"]


def test_check_and_formulas() -> None:
    assert [f for f in tscx.check(SPEC) if f.get("severity") == "error"] == []
    f = tscx.formulas(SPEC)
    assert isinstance(f, dict) and f


def test_errors_carry_the_command_lines_messages(tmp_path: Path) -> None:
    bad = tmp_path / "bad.tsc"
    bad.write_text("class Car {\n  v: real [m/s]\n}\nego: Car\nsituation S1 { ego.w > 1 }\n")
    findings = tscx.check(bad)
    assert any(f["severity"] == "error" and "bad.tsc:5:" in f["report"] for f in findings), findings
    with pytest.raises(tscx.TscxError, match="bad.tsc:5:"):
        tscx.Monitor(bad)
    with pytest.raises(tscx.TscxError, match="cannot read"):
        tscx.Monitor(tmp_path / "missing.tsc")
    with pytest.raises(tscx.TscxError, match="no such file"):
        tscx.Monitor(SPEC).run(tmp_path / "missing.jsonl")
    with pytest.raises(tscx.TscxError, match="unknown option"):
        tscx.Monitor(SPEC, horizn=3)
    with pytest.raises(tscx.TscxError, match="give --map"):
        tscx.Monitor(SPEC).run(CSV)


def test_a_plan_gives_the_events_of_its_spec_and_fixes_its_parameters(tmp_path: Path) -> None:
    binary = os.environ.get("TSCX")
    if not binary:
        pytest.skip("set TSCX to a tscx binary to compile a plan")
    plan = tmp_path / "overtaking.tscp"
    subprocess.run([binary, "compile", str(SPEC), "--out", str(plan)], capture_output=True, check=True)
    from_spec = tscx.Monitor(SPEC).run(NOMINAL).to_pylist()
    from_plan = tscx.Monitor(str(plan)).run(NOMINAL).to_pylist()
    assert from_plan == from_spec
    with pytest.raises(tscx.TscxError, match="fixed when it was compiled"):
        tscx.Monitor(str(plan), params={"safe_dist": 30})
    damaged = tmp_path / "damaged.tscp"
    data = bytearray(plan.read_bytes())
    data[len(data) // 2] ^= 1
    damaged.write_bytes(bytes(data))
    with pytest.raises(tscx.TscxError, match="checksum"):
        tscx.Monitor(str(damaged))
