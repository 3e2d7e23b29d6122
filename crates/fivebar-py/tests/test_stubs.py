"""The type stubs agree with the compiled module (mypy's stubtest: names, parameters,
defaults, positional-only markers), so `_native.pyi` cannot drift from the binding."""

import os
import subprocess
import sys


def test_stubtest_passes(tmp_path):
    env = dict(os.environ, MYPY_CACHE_DIR=str(tmp_path / "mypy-cache"))
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fivebar._native", "--ignore-disjoint-bases"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
