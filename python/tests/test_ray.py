"""Ray Data on a local Ray: the example of ``docs/fleet.md`` (run as written there, but
for writing to object storage) gives the events of ``tscx batch`` on 10 simulated drives,
row for row. Needs ray[data] and a tscx binary (TSCX) to simulate and batch.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path
from typing import Any, Dict

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from drives import by_drive, simulate, tscx_bin

ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[2]


def docs_example() -> str:
    """The Ray block of docs/fleet.md without its last line (the write to S3)."""
    text = (ROOT / "docs" / "fleet.md").read_text()
    section = text[text.index("### Ray"):]
    m = re.search(r"```python\n(.*?)```", section, re.S)
    assert m, "docs/fleet.md has a Python block under ### Ray"
    lines = m.group(1).rstrip("\n").split("\n")
    assert "write_parquet" in lines[-1]
    return "\n".join(lines[:-1])


def test_ray_example_gives_exactly_the_batch_events(tmp_path: Path) -> None:
    binary = tscx_bin()
    paths = simulate(binary, tmp_path, 10)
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
