"""`tscx batch` read back with pyarrow: every event of every drive, in order, as
`tscx monitor` writes it, with typed columns; the drives table beside it.

Run by `.ci/run` as `TSCX=target/release/tscx python3 -m pytest tests/python`.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from binary import SPEC, run


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fleet")
    for i, scenario in enumerate(["overtaking", "abort", "overtake-right", "blocked", "noisy"] * 2):
        out = d / f"drive-{i:02}.jsonl"
        r = run("simulate", "--scenario", scenario, "--seed", str(i), "--out", str(out))
        assert r.returncode == 0, r.stderr
    (d / "broken.jsonl").write_text('{"t": 0.0, "ego": \n')
    return d


def monitor(path: Path) -> list[dict[str, Any]]:
    r = run("monitor", SPEC, "--input", str(path), "--format", "jsonl")
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


def test_the_events_table_is_the_monitor_streams_row_for_row(fleet: Path, tmp_path: Path) -> None:
    out = tmp_path / "events.parquet"
    r = run("batch", SPEC, str(fleet), "--out", str(out), "--jobs", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    table = pq.read_table(out)
    assert table.schema.field("t").type == pa.float64()
    assert table.schema.field("drive").type == pa.int32()
    assert pa.types.is_map(table.schema.field("binding").type)
    rows = table.to_pylist()
    drives = pq.read_table(tmp_path / "events.drives.parquet").to_pylist()
    assert [d["path"] for d in drives] == sorted(str(p) for p in fleet.glob("*.jsonl"))
    at = 0
    for d in drives:
        want = monitor(Path(d["path"]))
        got = rows[at : at + d["events"]]
        at += d["events"]
        assert len(got) == len(want), d["path"]
        for g, w in zip(got, want):
            assert g["drive"] == d["drive"] and g["path"] == d["path"]
            assert g["event"] == w["event"]
            assert g["t"] == w["t"]
            assert g["explanation"] == w.get("explanation")
            assert dict(g["binding"]) == w.get("binding", {})
            if w["event"] == "outcome":
                assert (g["kind"], g["manoeuvre"], g["lead_time"]) == (w["kind"], w["manoeuvre"], w["lead_time"])
    assert at == len(rows)
    broken = next(d for d in drives if d["path"].endswith("broken.jsonl"))
    assert broken["bad_frames"] == 1 and not broken["failed"]
