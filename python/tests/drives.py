"""What the Spark and Ray tests share: the tscx binary, simulated drives, and events
grouped by drive for comparing row for row."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest

SCENARIOS = ["overtaking", "abort", "overtake-right", "blocked", "noisy"]


def tscx_bin() -> str:
    """The binary named by TSCX; the test is skipped without one."""
    b = os.environ.get("TSCX")
    if not b:
        pytest.skip("set TSCX to a tscx binary")
    return b


def simulate(binary: str, tmp_path: Path, n: int) -> List[str]:
    """`n` simulated drives of the five scenarios in turn, as JSON Lines files."""
    paths = []
    for i in range(n):
        p = tmp_path / f"drive-{i:02}.jsonl"
        subprocess.run([binary, "simulate", "--scenario", SCENARIOS[i % 5], "--seed", str(i), "--out", str(p)],
                       check=True, capture_output=True)
        paths.append(str(p))
    return paths


def by_drive(rows: List[Dict[str, Any]]) -> Dict[int, List[Dict[str, Any]]]:
    """Rows grouped by drive, each binding as sorted pairs (Spark gives a dict, pyarrow a
    list of pairs)."""
    out: Dict[int, List[Dict[str, Any]]] = {}
    for r in rows:
        r = dict(r)
        b = r.get("binding") or []
        r["binding"] = sorted(b.items() if isinstance(b, dict) else b)
        out.setdefault(r["drive"], []).append(r)
    return out
