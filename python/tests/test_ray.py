"""Ray Data on a local Ray: the example of ``docs/fleet.md`` (run as written there, but
for writing to object storage) gives the events of ``tscx batch`` on 10 simulated drives,
row for row. Needs ray[data] and a tscx binary (TSCX) to simulate and batch.
"""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[2]


def tscx_bin() -> str:
    b = os.environ.get("TSCX")
    if not b:
        pytest.skip("set TSCX to a tscx binary")
    return b


def docs_example() -> str:
    """The Ray block of docs/fleet.md without its last line (the write to S3)."""
    text = (ROOT / "docs" / "fleet.md").read_text()
    section = text[text.index("### Ray"):]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "docs/fleet.md has a Python block under ### Ray"
    lines = m.group(1).rstrip("\n").split("\n")
    assert "write_parquet" in lines[-1]
    return "\n".join(lines[:-1])


def by_drive(rows: List[Dict[str, Any]]) -> Dict[int, List[Dict[str, Any]]]:
    out: Dict[int, List[Dict[str, Any]]] = {}
    for r in rows:
        r = dict(r)
        r["binding"] = sorted(r.get("binding") or [])
        out.setdefault(r["drive"], []).append(r)
    return out


def test_ray_example_gives_exactly_the_batch_events(tmp_path: Path) -> None:
    binary = tscx_bin()
    scenarios = ["overtaking", "abort", "overtake-right", "blocked", "noisy"]
    paths = []
    for i in range(10):
        p = tmp_path / f"drive-{i:02}.jsonl"
        subprocess.run([binary, "simulate", "--scenario", scenarios[i % 5], "--seed", str(i), "--out", str(p)],
                       check=True, capture_output=True)
        paths.append(str(p))
    out = tmp_path / "batch.parquet"
    subprocess.run([binary, "batch", "builtin:overtaking", *paths, "--out", str(out)], check=True,
                   capture_output=True)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    try:
        scope: Dict[str, Any] = {"paths": paths}
        exec(compile(docs_example(), "docs/fleet.md", "exec"), scope)
        got = pa.concat_tables(ray.get(scope["events"].to_arrow_refs()))
        want = pq.read_table(out)
        assert got.schema.names == want.schema.names
        g, w = by_drive(got.to_pylist()), by_drive(want.to_pylist())
        assert sorted(g) == list(range(10))
        assert g == w
    finally:
        ray.shutdown()
