"""Spark in local mode (`local[2]`): the events of 20 simulated drives from
`tscx.spark.monitor_files` equal `tscx batch`'s Parquet table on the same files, row for
row. Needs pyspark, Java 17 and a tscx binary (TSCX) to simulate and batch.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest

pyspark = pytest.importorskip("pyspark")

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "examples" / "overtaking.tsc")


def tscx_bin() -> str:
    b = os.environ.get("TSCX")
    if not b:
        pytest.skip("set TSCX to a tscx binary")
    return b


def by_drive(rows: List[Dict[str, Any]]) -> Dict[int, List[Dict[str, Any]]]:
    out: Dict[int, List[Dict[str, Any]]] = {}
    for r in rows:
        r = dict(r)
        r["binding"] = sorted((r.get("binding") or {}).items())
        out.setdefault(r["drive"], []).append(r)
    return out


def test_spark_gives_exactly_the_batch_events(tmp_path: Path) -> None:
    from pyspark.sql import SparkSession

    import tscx.spark

    binary = tscx_bin()
    scenarios = ["overtaking", "abort", "overtake-right", "blocked", "noisy"]
    paths = []
    for i in range(20):
        p = tmp_path / f"drive-{i:02}.jsonl"
        subprocess.run([binary, "simulate", "--scenario", scenarios[i % 5], "--seed", str(i), "--out", str(p)],
                       check=True, capture_output=True)
        paths.append(str(p))
    out = tmp_path / "batch.parquet"
    subprocess.run([binary, "batch", SPEC, *paths, "--out", str(out)], check=True, capture_output=True)
    # Local mode on the loopback interface only.
    spark = (SparkSession.builder.master("local[2]").appName("tscx-test")
             .config("spark.ui.enabled", "false").config("spark.sql.session.timeZone", "UTC")
             .config("spark.driver.bindAddress", "127.0.0.1").config("spark.driver.host", "127.0.0.1")
             .getOrCreate())
    try:
        got = tscx.spark.monitor_files(spark, SPEC, paths)
        want = spark.read.parquet(str(out))
        assert [f.name for f in got.schema.fields] == [f.name for f in want.schema.fields]
        assert [f.dataType for f in got.schema.fields] == [f.dataType for f in want.schema.fields]
        g, w = by_drive([r.asDict() for r in got.collect()]), by_drive([r.asDict() for r in want.collect()])
        assert sorted(g) == list(range(20))
        assert g == w
    finally:
        spark.stop()
