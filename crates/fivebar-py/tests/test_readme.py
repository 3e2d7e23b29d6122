"""The READMEs' Python quick starts work as pasted."""

import re
from pathlib import Path

import pytest

HERE = Path(__file__).resolve()
READMES = [HERE.parents[1] / "README.md", HERE.parents[3] / "README.md"]


@pytest.mark.parametrize("readme", READMES, ids=["crate", "root"])
def test_quick_start_runs(readme, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", readme.read_text(), flags=re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, str(readme), "exec"), {"__name__": "__readme__"})
    assert (tmp_path / "ct.mcap").exists()
