"""The `tscx` binary the command-line tests run: `$TSCX`, or the release build."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "examples" / "overtaking.tsc")


def tscx() -> str:
    binary = os.environ.get("TSCX", str(ROOT / "target" / "release" / "tscx"))
    if not Path(binary).is_file():
        pytest.skip(f"no tscx binary at {binary}: set TSCX")
    return binary


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([tscx(), *args], capture_output=True, text=True, cwd=ROOT)
