"""The event stream against docs/events.schema.json with an independent validator
(PyPI jsonschema, draft 2020-12): what `tscx monitor` writes over the fixtures, with
--every-frame, --stats, a look-ahead and an error model, and over a line that is no
frame. The Rust test (crates/tscx/tests/it/events.rs) covers every kind; this one holds
its small validator to the standard's.

Run by `.ci/run` as `TSCX=target/release/tscx python3 -m pytest tests/python`.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from binary import ROOT, SPEC, tscx


def events(*args: str) -> list[dict[str, Any]]:
    r = subprocess.run(
        [tscx(), "monitor", SPEC, "--format", "jsonl", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    schema = json.loads((ROOT / "docs" / "events.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize(
    "args",
    [
        ["--input", "tests/fixtures/overtaking-nominal.jsonl", "--every-frame", "--stats"],
        ["--input", "tests/fixtures/overtaking-abort.jsonl", "--look-ahead", "4", "--stats"],
        ["--input", "tests/fixtures/overtaking-noisy.jsonl", "--error", "pos=0.3", "--every-frame"],
        ["--input", "tests/fixtures/highway_overtake_20hz.csv", "--map", "examples/highway-env.toml"],
    ],
)
def test_every_line_validates(validator: jsonschema.Draft202012Validator, args: list[str]) -> None:
    lines = events(*args)
    assert len(lines) > 5
    for line in lines:
        errors = [e.message for e in validator.iter_errors(line)]
        assert not errors, (line, errors)


def test_a_bad_line_validates_and_a_foreign_field_does_not(
    validator: jsonschema.Draft202012Validator, tmp_path: Path
) -> None:
    nominal = (ROOT / "tests" / "fixtures" / "overtaking-nominal.jsonl").read_text().splitlines()
    drive = tmp_path / "bad.jsonl"
    drive.write_text("\n".join(nominal[:5] + ['{"t": oops}'] + nominal[5:10]) + "\n")
    lines = events("--input", str(drive))
    bad = [e for e in lines if e["event"] == "bad_frame"]
    assert len(bad) == 1 and bad[0]["line"] == 6
    for line in lines:
        validator.validate(line)
    enter = next(e for e in lines if e["event"] == "enter")
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({**enter, "surprise": 1})
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({k: v for k, v in enter.items() if k != "binding"})
