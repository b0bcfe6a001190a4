"""DistillDrive student: each loss term on a case with a known answer, the network's shapes and determinism,
and one tiny online-distillation schedule end to end (collect -> distil -> resume -> drive)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from agents.distilldrive.agent import load_model, load_weights
from agents.distilldrive.distill import (
    DecoderAdapter,
    Matches,
    classification_distillation,
    decoder_distillation,
    instance_distillation,
    match,
    relative_mse,
)
from agents.distilldrive.losses import LossConfig, speed_ranges
from agents.distilldrive.model import TeacherConfig
from agents.distilldrive.student import GenerativeModule, Student, StudentConfig, gaussian_kl, status_memory
from simbench.observe.bev import CHANNELS

torch.set_num_threads(1)
ROOT = Path(__file__).parents[1]


def test_gaussian_kl_is_the_closed_form():
    g = torch.Generator().manual_seed(0)
    mu_q, mu_p, logvar_q, logvar_p = (torch.randn(5, 7, generator=g) for _ in range(4))
    q = torch.distributions.Normal(mu_q, (0.5 * logvar_q).exp())
    p = torch.distributions.Normal(mu_p, (0.5 * logvar_p).exp())
    expected = torch.distributions.kl_divergence(q, p).sum(-1)
    torch.testing.assert_close(gaussian_kl(mu_q, logvar_q, mu_p, logvar_p), expected)
    assert gaussian_kl(mu_q, logvar_q, mu_q, logvar_q).abs().max() < 1e-6


def test_classification_distillation_is_kl_teacher_to_student_over_the_command():
    g = torch.Generator().manual_seed(1)
    teacher, student = torch.randn(4, 18, generator=g), torch.randn(4, 18, generator=g)
    command = torch.tensor([0, 1, 2, 1])
    assert classification_distillation(teacher, teacher, command).abs() < 1e-6
    own = command[:, None] * 6 + torch.arange(6)
    t = teacher.gather(1, own).softmax(-1)
    s = student.gather(1, own).softmax(-1)
    forward = (t * (t.log() - s.log())).sum(-1).mean()
    torch.testing.assert_close(classification_distillation(student, teacher, command), forward)
    assert not torch.isclose(classification_distillation(teacher, student, command), forward)
    # the other commands' logits do not enter
    other = student.clone()
    other[0, 6:] += 100.0
    torch.testing.assert_close(
        classification_distillation(other[:1], teacher[:1], command[:1]),
        classification_distillation(student[:1], teacher[:1], command[:1]),
    )


def test_feature_distillation_is_scale_free_and_zero_at_equality():
    g = torch.Generator().manual_seed(2)
    teacher = 3.0 * torch.randn(2, 5, 8, generator=g)
    assert relative_mse(teacher, teacher) == 0
    assert relative_mse(torch.zeros_like(teacher), teacher) == pytest.approx(1.0)
    assert relative_mse(torch.zeros_like(teacher), 10 * teacher) == pytest.approx(1.0)
    matches = Matches(torch.tensor([0, 1]), torch.tensor([2, 0]), torch.tensor([4, 1]))
    student = torch.zeros(2, 3, 8)
    student[0, 2], student[1, 0] = teacher[0, 4], teacher[1, 1]
    assert instance_distillation(student, teacher, matches) == 0  # only the matched pairs are compared


def test_the_adapter_is_a_two_layer_mlp_trained_beside_the_student():
    adapter = DecoderAdapter(8)
    assert [type(m).__name__ for m in adapter.net] == ["Linear", "ReLU", "Linear"]
    features = torch.randn(2, 2, 18, 8)
    loss = decoder_distillation(features, torch.randn(2, 2, 18, 8), adapter)
    loss.backward()
    assert all(p.grad is not None for p in adapter.parameters())


def boxes(xy: list[tuple[float, float]]) -> torch.Tensor:
    out = torch.zeros(len(xy), 6)
    out[:, :2] = torch.tensor(xy) / 50.0
    out[:, 2] = 1.0
    return out


def test_hungarian_matching_pairs_each_query_with_its_agent():
    targets = boxes([(30.0, 0.0), (10.0, 3.5), (-5.0, -3.5), (80.0, 0.0)])[None]
    visible = torch.tensor([[True, True, True, False]])  # the agent 80 m ahead is outside the raster
    predicted = boxes([(-5.2, -3.4), (0.0, 0.0), (29.0, 0.3), (10.5, 3.0)])[None]
    objectness = torch.zeros(1, 4)
    found = match(objectness, predicted, targets, visible, hungarian=True)
    assert dict(zip(found.query.tolist(), found.slot.tolist())) == {0: 2, 2: 0, 3: 1}
    assert found.frame.tolist() == [0, 0, 0]
    fixed = match(objectness, predicted, targets, visible, hungarian=False)  # i-th query, i-th nearest agent
    assert dict(zip(fixed.query.tolist(), fixed.slot.tolist())) == {0: 2, 1: 1, 2: 0}
    nobody = match(objectness, predicted, targets, torch.zeros_like(visible), hungarian=True)
    assert len(nobody.frame) == 0


def make_student(generative: bool = True) -> Student:
    torch.manual_seed(0)
    anchors = torch.randn(18, 8, 3)
    return Student(StudentConfig(planner=TeacherConfig(dim=32, heads=2), generative=generative), anchors, 96)


def bev_batch(batch: int = 3) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(3)
    status = torch.zeros(batch, 10)
    status[:, 6] = 10.0
    bev = (torch.rand(batch, len(CHANNELS), 96, 96, generator=g) > 0.9).to(torch.uint8) * 255
    return {"bev": bev, "status": status, "command": torch.tensor([0, 1, 2])[:batch]}


def test_status_memory_dead_reckons_a_constant_turn():
    """Driving the memory's past poses forward at the status's speed and yaw rate must reach the ego."""
    status = torch.zeros(3, 10)
    status[:, 0] = torch.tensor([1.0, 0.0, 0.0])  # acceleration m/s^2
    status[:, 5] = torch.tensor([0.0, 0.25, -0.25])  # yaw rate rad/s
    status[:, 6] = 10.0  # speed m/s
    memory = status_memory(status)
    assert memory.shape == (3, 4, 6) and bool((memory[..., 5] == 1).all())
    assert torch.allclose(memory[:, -1, :4], torch.tensor([0.0, 0.0, 1.0, 0.0]).expand(3, 4))
    assert torch.allclose(memory[0, :, 0], torch.tensor([-15.0, -10.0, -5.0, 0.0]))  # straight, 10 m/s
    assert torch.allclose(memory[0, :, 4], torch.tensor([8.5, 9.0, 9.5, 10.0]))  # speeds back from the accel
    for b, yaw_rate in ((1, 0.25), (2, -0.25)):
        x, y, cos, sin = memory[b, 0, :4].double()
        assert torch.isclose(torch.atan2(sin, cos), torch.tensor(-1.5 * yaw_rate, dtype=torch.float64), atol=1e-6)
        # forward Euler integration from the oldest pose over 1.5 s lands on the ego at the origin
        heading, dt = float(torch.atan2(sin, cos)), 1e-4
        for _ in range(15000):
            x, y = x + 10.0 * dt * np.cos(heading), y + 10.0 * dt * np.sin(heading)
            heading += yaw_rate * dt
        assert abs(float(x)) < 1e-2 and abs(float(y)) < 1e-2
    assert float(memory[1, 0, 1]) > 0 > float(memory[2, 0, 1])  # a left turn came from the left of the arc


def test_student_shapes_and_deterministic_inference():
    student = make_student().eval()
    batch = bev_batch()
    with torch.no_grad():
        out = student(batch)
        torch.manual_seed(123)  # inference draws no noise: the random state does not matter
        again = student(batch)
    assert out["logits"].shape == (3, 18)
    assert out["trajectories"].shape == (3, 18, 8, 3)
    assert out["status"].shape == (3, 10)
    assert out["decoder_features"].shape == (3, 2, 18, 32)
    assert out["agent_features"].shape == (3, 16, 32) and out["motion"].shape == (3, 16, 8, 2)
    assert "generative_kl" not in out
    torch.testing.assert_close(out["trajectories"], again["trajectories"], rtol=0, atol=0)


def test_generative_module_samples_the_future_in_training_and_takes_the_present_mean_after():
    torch.manual_seed(0)
    module = GenerativeModule(8)
    x = torch.randn(2, 3, 8)
    future = torch.randn(2, 3, 8, 2)
    valid = torch.tensor([[True, True, False], [True, False, False]])
    _, kl = module(x, future, valid, zeta=0.5)
    assert kl is not None and kl > 0
    one, _ = module(x, future, valid, zeta=0.5)
    two, _ = module(x, future, valid, zeta=0.5)
    assert not torch.equal(one, two)  # a sample each call
    assert torch.equal(one[1, 1:], two[1, 1:])  # no future recorded: the present mean, no sample
    inferred, none = module(x, None, None, zeta=0.5)
    assert none is None
    torch.testing.assert_close(inferred, module(x, None, None, zeta=1.0)[0], rtol=0, atol=0)


def test_each_frame_gets_its_scenarios_speed_range():
    batch = {"command": torch.zeros(2, dtype=torch.long), "speed_range": torch.tensor([[0.0, 10.0], [0.0, 30.0]])}
    assert speed_ranges(batch, LossConfig()).tolist() == [[0.0, 10.0], [0.0, 30.0]]
    del batch["speed_range"]
    assert speed_ranges(batch, LossConfig(speed_range=(0.0, 16.0))).tolist() == [[0.0, 16.0]] * 2


def tiny_recipe(tmp_path: Path, name: str, **changes) -> Path:
    recipe = {
        "output": str(tmp_path / f"{name}.safetensors"),
        "run_dir": str(tmp_path / name),
        "teacher": str(ROOT / "agents" / "weights" / "teacher.safetensors"),
        "scenarios": ["tests/data/merge-short.yaml"],
        "seed": 0,
        "batch_size": 16,
        "threads": 1,
        "workers": 1,
        "validation_share": 0.34,
        "model": {"agent_queries": 4, "agent_layers": 1},
        "rounds": [
            {"driver": "expert", "episodes": 3, "first_seed": 0, "epochs": 1},
            {"driver": "learner", "episodes": 1, "first_seed": 10, "epochs": 1},
        ],
    } | changes
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(recipe))
    return path


def test_online_distillation_schedule_end_to_end(tmp_path, monkeypatch):
    """One expert round and one round the student drives, distilled, resumed, driven: the CI-sized schedule."""
    from simbench.runner import Job, run_episode
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    recipe = tiny_recipe(tmp_path, "student")
    load_trainer("student")(recipe, None)
    state, metadata = load_weights(tmp_path / "student.safetensors")
    assert metadata["kind"] == "student" and metadata["bev"]["size"] == 96
    assert any(k.startswith("qnets.") for k in state)  # the RL term's Q networks travel with the weights
    assert not any(k.startswith("adapter.") for k in state)  # the adapter is used only in training
    log = (tmp_path / "student" / "log.csv").read_text().splitlines()
    assert len(log) == 3  # header and two rounds
    for term in ("il_traj", "il_cls", "detection", "motion", "generative_kl", "rl_q", "kd_instance", "kd_decoder"):
        assert f"train_{term}" in log[0], term
    learner = yaml.safe_load((tmp_path / "student" / "round1" / "manifest.json").read_text())
    assert learner["scenarios"]["merge-short"]["driver"] == "student"

    # an interrupted run resumes: the finished rounds are neither collected nor trained again
    checkpoint = tmp_path / "student" / "round1.safetensors"
    written = checkpoint.stat().st_mtime_ns
    load_trainer("student")(recipe, None)
    assert checkpoint.stat().st_mtime_ns == written
    assert torch.equal(load_weights(tmp_path / "student.safetensors")[0]["planner.anchors"], state["planner.anchors"])

    monkeypatch.setenv("SIMBENCH_STUDENT_WEIGHTS", str(tmp_path / "student.safetensors"))
    record = run_episode(Job("student", "tests/data/merge-short.yaml", 5))
    assert record["failure"] is None and record["steps"] > 0


def test_the_imitation_arm_trains_without_the_teachers_targets(tmp_path, monkeypatch):
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    changes = {
        "model": {"agent_queries": 4, "agent_layers": 1, "generative": False},
        "loss": {"rl_weight": 0.0},
        "distill": {"kd_weight": 0.0},
        "rounds": [
            {"driver": "expert", "episodes": 2, "first_seed": 0, "epochs": 1},
            {"driver": "none", "epochs": 1, "ego_memory": "status"},  # trains on round 0's data, collects nothing
        ],
    }
    load_trainer("student")(tiny_recipe(tmp_path, "student-il", **changes), None)
    state, metadata = load_weights(tmp_path / "student-il.safetensors")
    assert load_weights(tmp_path / "student-il" / "round0.safetensors")[1]["model"]["ego_memory"] == "speed"
    assert metadata["model"]["ego_memory"] == "status"  # the switch travels with the weights
    assert not (tmp_path / "student-il" / "round1").exists()
    assert len((tmp_path / "student-il" / "log.csv").read_text().splitlines()) == 3
    assert not any(k.startswith(("qnets.", "ego_generative.", "agent_generative.")) for k in state)
    header = (tmp_path / "student-il" / "log.csv").read_text().splitlines()[0]
    assert "kd_" not in header and "generative" not in header and "rl_" not in header
    model, _ = load_model(tmp_path / "student-il.safetensors")
    assert isinstance(model, Student) and model.cfg.ego_memory == "status"


def test_an_ablation_trains_from_scratch_on_another_runs_collected_rounds(tmp_path, monkeypatch):
    """data_from: every round collected by the source run is this run's data, and this run collects nothing."""
    from simbench.errors import UserError
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    small = {"model": {"agent_queries": 4, "agent_layers": 1, "generative": False}, "loss": {"rl_weight": 0.0}}
    source = {
        "rounds": [
            {"driver": "expert", "episodes": 2, "first_seed": 0, "epochs": 1},
            {"driver": "expert", "episodes": 1, "first_seed": 10, "epochs": 1},
            {"driver": "none", "epochs": 1},
        ]
    }
    load_trainer("student")(tiny_recipe(tmp_path, "source", **small, **source), None)
    offline = {"data_from": str(tmp_path / "source"), "rounds": [{"driver": "none", "epochs": 1}]}
    load_trainer("student")(tiny_recipe(tmp_path, "row", **small, **offline), None)
    source_frames = [int(r["train_frames"]) for r in csv.DictReader(open(tmp_path / "source" / "log.csv"))]
    row_frames = [int(r["train_frames"]) for r in csv.DictReader(open(tmp_path / "row" / "log.csv"))]
    assert row_frames == [source_frames[-1]]
    assert source_frames[-1] > source_frames[0]  # both collected rounds' frames
    assert sorted(p.name for p in (tmp_path / "row").iterdir()) == ["log.csv", "round0.safetensors"]

    with pytest.raises(UserError, match="no collected rounds"):
        load_trainer("student")(tiny_recipe(tmp_path, "orphan", **offline | {"data_from": str(tmp_path / "no")}), None)
    collecting = {"data_from": str(tmp_path / "source"), "rounds": source["rounds"]}
    with pytest.raises(UserError, match="with data_from every round's driver must be 'none'"):
        load_trainer("student")(tiny_recipe(tmp_path, "bad", **collecting), None)


@pytest.mark.parametrize(
    ("round_", "words"),
    [
        ({"driver": "none", "episodes": 3, "epochs": 1}, "driver 'none' collects 0 episodes"),
        ({"driver": "learner", "first_seed": 10, "epochs": 1}, "at least 1"),
        ({"driver": "none", "epochs": 1, "ego_memory": "past"}, "'speed' or 'status'"),
    ],
)
def test_a_round_that_does_not_fit_its_driver_is_refused(tmp_path, round_, words):
    from agents.distilldrive.student_train import StudentRecipe
    from simbench.errors import UserError
    from simbench.recipe import load_config

    rounds = [{"driver": "expert", "episodes": 3, "first_seed": 0, "epochs": 1}, round_]
    with pytest.raises(UserError, match=words):
        load_config(StudentRecipe, tiny_recipe(tmp_path, "bad", rounds=rounds))


def test_a_first_round_the_student_drives_is_refused(tmp_path):
    from simbench.errors import UserError
    from simbench.training import load_trainer

    rounds = [{"driver": "learner", "episodes": 1, "first_seed": 0, "epochs": 1}]
    with pytest.raises(UserError, match="first round's driver must be 'expert'"):
        load_trainer("student")(tiny_recipe(tmp_path, "bad", rounds=rounds), None)
    assert not (tmp_path / "bad").exists()


def test_the_raster_view_teacher_sees_only_what_the_students_raster_shows():
    from agents.distilldrive.agent import TeacherRasterViewAgent
    from simbench.observe.structured import StructuredObservation

    agent = TeacherRasterViewAgent()
    assert agent.raster.metres_ahead > 55.0
    agents = np.zeros((3, 4, 9), np.float32)
    agents[..., 8] = 1.0
    agents[0, :, 0] = 20.0  # inside at every step
    agents[1, :, 0] = 70.0  # beyond the raster's 55.4 m
    agents[2, :, 0] = [60.0, 58.0, 56.0, 40.0]  # entered the raster at its last step
    lanes = np.zeros((2, 3, 8), np.float32)
    lanes[0, :, 0] = [10.0, 50.0, 90.0]
    lanes[1, :, 1] = [-40.0, 0.0, 40.0]
    structured = StructuredObservation(
        agents=agents,
        agent_mask=np.ones(3, bool),
        agent_ids=np.arange(3),
        lanes=lanes,
        lane_mask=np.ones((2, 3), bool),
        lane_types=np.zeros(2, np.int64),
        command=1,
        status=np.zeros(10, np.float32),
        ego_history=np.zeros((4, 6), np.float32),
    )
    cut = agent.cut(structured)
    assert cut.agent_mask.tolist() == [True, False, True]
    assert cut.agents[2, :, 8].tolist() == [0.0, 0.0, 0.0, 1.0]
    assert cut.lane_mask.tolist() == [[True, True, False], [False, True, False]]
    assert structured.agent_mask.all()  # the observation itself is left as it was
