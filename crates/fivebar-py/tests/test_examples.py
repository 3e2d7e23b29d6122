"""The Python examples run and write their figures (into a temporary directory here)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "python"


@pytest.mark.parametrize(
    "script,args,outputs",
    [
        ("circle.py", ["--logs", "{tmp}/logs"], ["python-circle-paths.png", "python-circle-error-torque.png"]),
        ("workspace.py", [], ["python-workspace.png"]),
    ],
)
def test_example_writes_its_figures(tmp_path, script, args, outputs):
    argv = [a.format(tmp=tmp_path) for a in args]
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--out", str(tmp_path), *argv],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    for name in outputs:
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_throughput_script_runs():
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "throughput.py"), "--n", "20000"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "points/s" in result.stdout and "us/call" in result.stdout
