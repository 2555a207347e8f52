"""The README's library example runs as printed."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(capsys):
    code = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert code, "README has no python example"
    exec(compile(code[0], str(README), "exec"), {})  # our own documentation
    assert "DIN 4150-3" in capsys.readouterr().out
