"""simbench installs like a library: a wheel built from the sources runs from another folder, without the checkout.

The wheel is unpacked with ``pip install --no-deps --target`` and put first on PYTHONPATH, so its dependencies come
from this test environment (no network, no second torch) while simbench, agents and scenarios come from the wheel;
the commands run from an empty folder, and the test checks that the modules really are the installed copies.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import simbench

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "simbench", "agents", "scenarios")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """(the wheel, the folder it is installed into); built from a copy, so no build files land in the checkout."""
    work = tmp_path_factory.mktemp("install")
    source = work / "source"
    source.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(ROOT / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", str(source), "-w", str(work / "dist")], check=True)
    (wheel,) = (work / "dist").glob("simbench-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--target", str(work / "site"), str(wheel)], check=True)
    return wheel, work / "site"


def _run(site: Path, cwd: Path, *command: str) -> subprocess.CompletedProcess:
    """command from cwd with the installed copy first on the path, and no netconvert on PATH (an installation
    needs none: the SUMO networks ship compiled)."""
    env = dict(os.environ, PYTHONPATH=str(site), SIMBENCH_CACHE=str(cwd / "cache"), PATH="/usr/bin:/bin")
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)


def test_the_wheel_carries_scenarios_weights_and_type_markers_but_no_checkout_files(installed):
    wheel, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for expected in (
        "scenarios/merge.yaml",
        "scenarios/sumo/sumo-merge/merge.netccfg",
        "scenarios/sumo/sumo-merge/sumo-merge.net.xml",
        "scenarios/sumo/sumo-intersection/intersection.nod.xml",
        "scenarios/sumo/sumo-crossing/sumo-crossing.net.xml",
        "scenarios/sumo-crossing.yaml",
        "agents/weights/teacher.safetensors",
        "agents/weights/ppo.json",
        "simbench/py.typed",
        "agents/py.typed",
        "simbench/__main__.py",
    ):
        assert expected in names
    assert any(name.endswith(".dist-info/licenses/LICENSE") for name in names)
    assert not any(name.startswith(("tests/", "configs/", "benchmarks/", "docs/")) for name in names)
    assert not any("teacher-dagger" in name for name in names)  # the recipes' inputs stay in the checkout


def test_the_installed_copy_runs_episodes_from_another_folder(installed, tmp_path):
    _, site = installed
    where = _run(
        site,
        tmp_path,
        sys.executable,
        "-c",
        "import agents, scenarios, simbench; from simbench.runner import code_digest; "
        "print(simbench.__file__, agents.__file__, scenarios.__file__, simbench.__version__, code_digest())",
    )
    assert where.returncode == 0, where.stderr
    *files, version, digest = where.stdout.split()
    assert all(Path(f).is_relative_to(site) for f in files), files
    assert version == simbench.__version__ and len(digest) == 64

    listed = _run(site, tmp_path, str(site / "bin" / "simbench"), "list")
    assert listed.returncode == 0 and "sumo-merge" in listed.stdout and "teacher" in listed.stdout, listed.stderr
    assert _run(site, tmp_path, sys.executable, "-m", "simbench", "--help").returncode == 0

    installed_files = sorted(site.rglob("*"))
    short_sumo = (ROOT / "scenarios" / "sumo-merge.yaml").read_text().replace("duration_s: 20", "duration_s: 4")
    (tmp_path / "sumo-short.yaml").write_text(short_sumo.replace("name: sumo-merge", "name: sumo-short"))
    shutil.copy(ROOT / "tests" / "data" / "merge-short.yaml", tmp_path)
    for agent, scenario in (("idm", "merge-short.yaml"), ("teacher", "sumo-short.yaml")):
        result = _run(
            site, tmp_path, str(site / "bin" / "simbench"), "run", "-a", agent, "-s", scenario, "--episodes", "1"
        )
        assert result.returncode == 0, result.stderr
        assert "failed" not in result.stderr, result.stderr
    assert len((tmp_path / "results.jsonl").read_text().splitlines()) == 2
    assert sorted(site.rglob("*")) == installed_files, "the runs wrote into the installed package"
