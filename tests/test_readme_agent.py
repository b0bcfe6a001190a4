"""README's example agent, taken from README itself, runs as its text says (so the two cannot drift)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_readme_example_agent_runs_from_its_folder(tmp_path):
    section = README.read_text().split("### Writing an agent", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    (tmp_path / "my_agent.py").write_text(code)
    simbench = str(Path(sys.executable).parent / "simbench")  # the console script, as README runs it
    command = [simbench, "run", "--agent", "my_agent:SteadyAgent", "--scenario", "merge"]
    result = subprocess.run(
        [*command, "--episodes", "1", "--out", "r.jsonl"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "SIMBENCH_CACHE": str(tmp_path / "cache")},
    )
    assert result.returncode == 0, result.stderr
    record = (tmp_path / "r.jsonl").read_text()
    assert '"failure": null' in record and '"agent": "my_agent:SteadyAgent"' in record
