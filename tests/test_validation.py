"""Bad input gets a clear message (UserError naming the file and field; exit code 2 from the CLI), never a
traceback: scenario fields read by the backends, checkpoints, agent names."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from simbench.agent import load_agent_class
from simbench.backends import check_spec
from simbench.checkpoints import load_state
from simbench.errors import UserError
from simbench.scenario import builtin_scenarios, load_scenario

HIGHWAY = "name: x\nbackend: highway\nmap: merge\nduration_s: 6\n"
SUMO = "name: x\nbackend: sumo\nmap: sumo-merge\n"
SUMO_ROUTE = SUMO + "road:\n  ego_route:\n    straight: [ramp, hw_acc, hw_out]\n"


def _spec(tmp_path, text: str):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path, load_scenario(str(path))


@pytest.mark.parametrize(
    "text, field, words",
    [
        ("name: x\nbackend: highway\nmap: nope\n", "map", "no map 'nope'"),
        (HIGHWAY + "road:\n  lane_count: 2\n", "road.lane_count", "unknown key"),
        (HIGHWAY + "traffic:\n  duration: 3\n", "traffic.duration", "set by simbench"),
        (HIGHWAY + "road:\n  lanes_count: two\n", "road.lanes_count", "must be a int"),
        (HIGHWAY + "road:\n  lanes_count: 0\n", "road.lanes_count", "must be in [1, 8]"),
        (HIGHWAY + "road:\n  lanes_count: 2.5\n", "road.lanes_count", "whole number"),
        (HIGHWAY + "traffic:\n  ramp_vehicles: -1\n", "traffic.ramp_vehicles", "must be in"),
        (HIGHWAY + "traffic:\n  vehicles_count: .nan\n", "traffic.vehicles_count", "must be a int"),
        ("name: x\nbackend: highway\nmap: intersection\ntraffic:\n  spawn_probability: 1.5\n", "spawn_probability", ""),
        ("name: x\nbackend: highway\nmap: highway\ntraffic:\n  ramp_vehicles: 3\n", "ramp_vehicles", "unknown key"),
        ("name: x\nbackend: sumo\nmap: nope\n", "map", "no map 'nope'"),
        (SUMO, "road.ego_route", "required"),
        (SUMO + "road:\n  ego_route: [ramp]\n", "road.ego_route", "mapping"),
        (SUMO + "road:\n  ego_route:\n    up: [ramp]\n", "road.ego_route", "unknown command 'up'"),
        (SUMO + "road:\n  ego_route:\n    straight: ramp\n", "road.ego_route.straight", "list of edge ids"),
        (SUMO_ROUTE + "  ego_depart_pos: -5\n", "road.ego_depart_pos", ">= 0"),
        (SUMO_ROUTE + "traffic:\n  vehicles_per_hour: 5\n", "traffic", "unknown key(s) vehicles_per_hour"),
        (SUMO_ROUTE + "traffic:\n  vehicles_per_hour_per_lane: fast\n", "vehicles_per_hour_per_lane", ">= 0"),
        (SUMO_ROUTE + "traffic:\n  turn_weights: {l: -1}\n", "traffic.turn_weights", ">= 0"),
    ],
)
def test_backend_fields_are_checked_with_file_and_field(tmp_path, text, field, words):
    path, spec = _spec(tmp_path, text)
    with pytest.raises(UserError) as error:
        check_spec(spec)
    message = str(error.value)
    assert str(path) in message and field in message and words in message, message


@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_shipped_scenarios_pass_the_checks(name: str) -> None:
    check_spec(load_scenario(name))


@pytest.mark.parametrize(
    "text, field",
    [
        ("- a\n- b\n", "<top level>"),
        ("name: x\nbackend: carla\nmap: m\n", "backend"),
        ("name: x\nbackend: highway\nmap: merge\nduration_s: true\n", "duration_s"),
        ("name: x\nbackend: highway\nmap: merge\nphysics_hz: 100\n", "physics_hz"),
        ("name: x\nbackend: highway\nmap: merge\nspeed_range: [10, 5]\n", "speed_range"),
        ("name: x\nbackend: highway\nmap: merge\nspeed_range: [false, 30]\n", "speed_range"),
        ("name: x\nbackend: highway\nmap: merge\nduration_s: .nan\n", "duration_s"),
        ("name: x\nbackend: highway\nmap: merge\ncommand: up\n", "command"),
        ("name: x\nbackend: highway\nmap: merge\nego_speed: -1\n", "ego_speed"),
        ("name: x\nbackend: highway\nmap: merge\nego_speed: true\n", "ego_speed"),
        ("name: x\nbackend: highway\nmap: merge\nroad: [1]\n", "road"),
        ("backend: highway\nmap: merge\n", "name"),
    ],
)
def test_scenario_fields_are_checked(tmp_path, text, field):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(UserError) as error:
        load_scenario(str(path))
    assert str(path) in str(error.value) and f"'{field}'" in str(error.value)


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """The CLI in a subprocess, with env added to this process's environment."""
    command = [sys.executable, "-m", "simbench.cli", *args]
    return subprocess.run(command, capture_output=True, text=True, env=os.environ | (env or {}))


def test_cli_rejects_a_bad_backend_field_and_invalid_yaml_with_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(HIGHWAY + "traffic:\n  vehicles_count: lots\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: [x\n")
    for path, words in ((bad, "traffic.vehicles_count"), (broken, "not valid YAML")):
        result = _cli("run", "--agent", "idm", "--scenario", str(path), "--out", str(tmp_path / "r.jsonl"))
        assert result.returncode == 2 and str(path) in result.stderr and words in result.stderr, result.stderr
        assert "Traceback" not in result.stderr


def test_a_user_file_may_not_take_a_shipped_scenarios_name_with_other_content(tmp_path):
    """Results are keyed by scenario name: a 'merge' that is not the shipped merge would mix with it."""
    shipped = Path("scenarios/merge.yaml").read_text()
    copy = tmp_path / "merge-copy.yaml"
    copy.write_text(shipped)
    assert load_scenario(str(copy)).to_dict() == load_scenario("merge").to_dict()  # the same scenario: fine
    changed = tmp_path / "denser.yaml"
    changed.write_text(shipped.replace("duration_s:", "duration_s: 21 #"))
    with pytest.raises(UserError, match="'merge' is a shipped scenario's name.*duration_s"):
        load_scenario(str(changed))
    result = _cli("run", "--agent", "idm", "--scenario", str(changed), "--out", str(tmp_path / "r.jsonl"))
    assert result.returncode == 2 and "give your scenario a name of its own" in result.stderr
    assert not (tmp_path / "r.jsonl").exists()


# -- agents: only registered names or an explicit module:Class ------------------------------------------


@pytest.mark.parametrize("name", ["agents/idm.py", "idm.IDMAgent", "tests.agents_for_tests"])
def test_an_agent_name_that_is_neither_registered_nor_module_class_is_refused(name):
    with pytest.raises(UserError, match="unknown agent"):
        load_agent_class(name)


@pytest.mark.parametrize(
    "target, words",
    [
        ("simbench.runner:Job", "is not an agent class"),
        ("simbench.runner:run_episode", "is not an agent class"),
        ("simbench.runner:REFERENCE_AGENT", "is not an agent class"),
        ("tests.agents_for_tests:Missing", "has no class 'Missing'"),
        ("tests.agents_for_tests:ActOnlyAgent", "neither subclasses simbench.agent.Agent nor has reset()"),
        ("no_such_module_xyz:Agent", "cannot import module"),
    ],
)
def test_cli_refuses_module_class_that_is_not_an_agent(tmp_path, target, words):
    result = _cli("run", "--agent", target, "--scenario", "tests/data/merge-short.yaml", "--out", str(tmp_path / "r"))
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "r").exists()  # refused before any episode


def test_a_duck_typed_agent_with_reset_and_act_is_accepted_and_one_without_reset_is_not():
    from tests.agents_for_tests import DuckTypedAgent

    assert load_agent_class("tests.agents_for_tests:DuckTypedAgent") is DuckTypedAgent
    with pytest.raises(UserError, match=r"nor has reset\(\)"):
        load_agent_class("tests.agents_for_tests:ActOnlyAgent")


# -- checkpoints load without executing code ---------------------------------------------------------------


def _torch():
    return pytest.importorskip("torch", reason="checkpoint loading needs torch (pip install torch)")


def test_missing_or_unsupported_checkpoints_are_refused_before_importing_torch(tmp_path):
    (tmp_path / "weights.npz").write_bytes(b"")
    for name, words in (("missing.pt", "not found"), ("weights.npz", "unsupported format")):
        with pytest.raises(UserError) as error:
            load_state(tmp_path / name)
        assert str(tmp_path / name) in str(error.value) and words in str(error.value)


class _Payload:
    """Unpickling this would run code (a weights-only load must refuse it)."""

    def __reduce__(self):
        return (exec, ("import pathlib; pathlib.Path('PWNED').touch()",))


def test_checkpoints_round_trip_safetensors_and_torch(tmp_path):
    torch = _torch()
    save_file = pytest.importorskip("safetensors.torch").save_file

    state = {"layer.weight": torch.arange(6.0).reshape(2, 3), "layer.bias": torch.zeros(2)}
    save_file(state, tmp_path / "w.safetensors")
    torch.save(state, tmp_path / "w.pt")
    for name in ("w.safetensors", "w.pt"):
        loaded = load_state(tmp_path / name)
        assert set(loaded) == set(state) and all(torch.equal(loaded[k], state[k]) for k in state)


def test_corrupt_or_code_carrying_checkpoints_raise_user_error_naming_the_file(tmp_path, monkeypatch):
    torch = _torch()
    pytest.importorskip("safetensors")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "garbage.safetensors").write_bytes(b"\x00\x01not a safetensors file")
    (tmp_path / "garbage.pt").write_bytes(b"PK\x03\x04 truncated zip")
    torch.save({"w": _Payload()}, tmp_path / "code.pt")  # a pickle that executes code when unpickled
    torch.save([torch.zeros(1)], tmp_path / "list.pt")  # loads, but is not a state dict
    cases = {
        "garbage.safetensors": "not a valid safetensors file",
        "garbage.pt": "cannot be loaded as torch weights",
        "code.pt": "weights_only=True",
        "list.pt": "state dict",
    }
    for name, words in cases.items():
        with pytest.raises(UserError) as error:
            load_state(tmp_path / name)
        assert str(tmp_path / name) in str(error.value) and words in str(error.value), str(error.value)
    assert not (tmp_path / "PWNED").exists()


@pytest.mark.parametrize(
    ("args", "env", "words"),
    [
        (
            ["run", "--agent", "teacher", "-s", "merge"],
            {"SIMBENCH_TEACHER_WEIGHTS": "missing.safetensors"},
            "not found",
        ),
        (["run", "--agent", "tests.agents_for_tests:BrokenSetupAgent", "-s", "merge"], {}, "no weights here"),
        (
            ["collect", "-s", "merge", "--driver", "teacher", "--episodes", "1"],
            {"SIMBENCH_TEACHER_WEIGHTS": "missing.safetensors"},
            "not found",
        ),
    ],
)
def test_an_agent_that_cannot_be_set_up_stops_the_command_before_any_episode(tmp_path, args, env, words):
    out = tmp_path / "out"
    result = _cli(*args, "--out", str(out), env=env)
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


@pytest.mark.parametrize("command", ["run", "collect", "train"])
def test_an_output_folder_behind_a_broken_link_is_refused_before_any_work(tmp_path, command):
    """A checkout whose `data` or `runs` is a link to another machine's disk: exit 2 naming the link."""
    link = tmp_path / "data"
    link.symlink_to(tmp_path / "elsewhere" / "data")
    config = tmp_path / "teacher.yaml"
    config.write_text(f"data: x\noutput: out.safetensors\nepochs: 1\nbatch_size: 2\nseed: 0\nrun_dir: {link}/run\n")
    args = {
        "run": ["run", "--agent", "idm", "-s", "merge", "--out", str(link / "r.jsonl")],
        "collect": ["collect", "-s", "merge", "--episodes", "1", "--out", str(link / "v2")],
        "train": ["train", "teacher", "--config", str(config)],
    }[command]
    result = _cli(*args)
    assert result.returncode == 2, result.stderr
    assert f"{link} is a link to {tmp_path / 'elsewhere' / 'data'}, which does not exist" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "elsewhere").exists()
