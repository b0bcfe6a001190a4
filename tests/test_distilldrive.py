"""DistillDrive teacher: shapes and masks, losses, vocabulary, weight loading, and the collect -> train -> run path."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from agents.distilldrive.agent import load_model, load_weights
from agents.distilldrive.data import oversample
from agents.distilldrive.losses import (
    LossConfig,
    StatusQNetworks,
    imitation_loss,
    plan_brakes,
    plan_launches,
    soft_labels,
    target_modes,
)
from agents.distilldrive.model import Teacher, TeacherConfig
from agents.distilldrive.vocab import STANDSTILL_M, build_vocabulary
from simbench.errors import UserError
from simbench.observe.structured import STATUS_SPEED

N_A, T, N_L, N_P = 32, 4, 32, 20
torch.set_num_threads(1)  # small models: threads only add contention on a shared 2-core machine


def synthetic_batch(batch: int = 8, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    agents = torch.randn(batch, N_A, T, 9, generator=g)
    agents[..., -1] = (torch.rand(batch, N_A, T, generator=g) > 0.3).float()
    t = torch.arange(1, 9, dtype=torch.float32) * 0.5
    speed = 5 + 20 * torch.rand(batch, 1, generator=g)
    plan = torch.stack([speed * t, torch.zeros(batch, 8), torch.zeros(batch, 8)], -1)
    status = torch.zeros(batch, 10)
    status[:, STATUS_SPEED] = speed[:, 0]
    return {
        "agents": agents,
        "agent_mask": agents[..., -1, -1] > 0,
        "lanes": torch.randn(batch, N_L, N_P, 8, generator=g),
        "lane_mask": torch.rand(batch, N_L, N_P, generator=g) > 0.2,
        "lane_types": torch.randint(0, 3, (batch, N_L), generator=g),
        "ego_history": torch.randn(batch, T, 6, generator=g),
        "status": status,
        "command": torch.randint(0, 3, (batch,), generator=g),
        "expert_plan": plan,
        "decision": torch.randint(0, 3, (batch,), generator=g),
    }


def make_teacher(dim: int = 32) -> Teacher:
    batch = synthetic_batch(64)
    anchors = build_vocabulary(batch["expert_plan"].numpy(), batch["command"].numpy(), seed=0)
    return Teacher(TeacherConfig(dim=dim, heads=2), torch.from_numpy(anchors))


def test_output_shapes_and_padding_does_not_leak():
    torch.manual_seed(0)
    model = make_teacher().eval()
    batch = synthetic_batch(4)
    out = model(batch)
    assert out["logits"].shape == (4, 18)
    assert out["trajectories"].shape == (4, 18, 8, 3)
    assert out["status"].shape == (4, 10)
    # Changing the features of padded agents / lane points must not change the output.
    changed = {k: v.clone() for k, v in batch.items()}
    changed["agents"][~batch["agent_mask"]] = 1e3
    changed["lanes"][~batch["lane_mask"]] = 1e3
    again = model(changed)
    torch.testing.assert_close(out["trajectories"], again["trajectories"])


def test_a_scene_without_lanes_plans_within_the_anchors_reach():
    """No lane within 60 m: the unpadded empty lane slot is a zero token, not -1e4 (which gave the shipped
    teacher 25,000 m trajectories and 17,000 logits)."""
    model, _ = load_model(Path(__file__).parents[1] / "agents" / "weights" / "teacher.safetensors")
    batch = synthetic_batch(2)
    batch["agent_mask"][:] = False
    batch["agents"][..., -1] = 0
    batch["lane_mask"][:] = False
    with torch.no_grad():
        out = model(batch)
    assert out["trajectories"][..., :2].abs().max() < 200.0  # 4 s at 30 m/s is 120 m
    assert out["logits"].abs().max() < 100.0


def test_vocabulary_groups_by_command_and_is_deterministic():
    rng = np.random.default_rng(0)
    plans = rng.normal(size=(300, 8, 3)).astype(np.float32)
    plans[:100, :, 1] += 10  # left-ish
    commands = np.repeat([0, 1, 2], 100)
    anchors = build_vocabulary(plans, commands, seed=3)
    assert anchors.shape == (18, 8, 3)
    np.testing.assert_array_equal(anchors, build_vocabulary(plans, commands, seed=3))
    assert anchors[:6, :, 1].mean() > 5 > anchors[6:, :, 1].mean()


def test_standstill_vocabulary_gives_standing_and_driving_off_their_own_modes():
    """Plain k-means spends a command's modes on the many fast plans and labels standing and driving off
    from standing with one slow mode; the standstill vocabulary separates the two."""
    steps = np.arange(1, 9)[:, None] * 0.5
    fast = [np.concatenate([v * steps, np.zeros((8, 2))], 1) for v in np.linspace(8, 30, 120)]
    launch = np.concatenate([0.6 * steps**2, np.zeros((8, 2))], 1)  # 0 -> 4.8 m/s, 9.6 m in 4 s
    plans = np.stack(fast + [launch] * 10 + [np.zeros((8, 3))] * 30).astype(np.float32)
    commands = np.ones(len(plans), np.int64)
    standing, driving_off = torch.zeros(1, 8, 3), torch.from_numpy(launch[None]).float()

    def labels(anchors: np.ndarray) -> tuple[int, ...]:
        anchors = torch.from_numpy(anchors)
        return tuple(int(target_modes(anchors, plan, torch.tensor([1]))[0, 0]) for plan in (standing, driving_off))

    stand_mode, launch_mode = labels(build_vocabulary(plans, commands, seed=0, kind="kmeans"))
    assert stand_mode == launch_mode
    anchors = build_vocabulary(plans, commands, seed=0, kind="standstill")
    stand_mode, launch_mode = labels(anchors)
    assert stand_mode == 6 != launch_mode  # the straight command's first mode stands still
    np.testing.assert_array_equal(anchors[::6], 0.0)
    assert (np.linalg.norm(anchors[7:12, -1, :2], axis=-1) >= STANDSTILL_M).all()
    with pytest.raises(ValueError, match="expected one of kmeans, standstill"):
        build_vocabulary(plans, commands, kind="stop")


def test_oversample_repeats_the_named_scenarios_shards():
    paths = [Path("d/intersection/seed0.npz"), Path("d/highway/seed0.npz"), Path("d/intersection/seed1.npz")]
    repeated = oversample(paths, {"intersection": 3}, "c.yaml")
    assert repeated.count(paths[0]) == repeated.count(paths[2]) == 3 and repeated.count(paths[1]) == 1
    assert oversample(paths, {}, "c.yaml") == paths
    with pytest.raises(UserError, match="no training shards of 'roundabout'"):
        oversample(paths, {"roundabout": 2}, "c.yaml")
    with pytest.raises(UserError, match="whole number"):
        oversample(paths, {"highway": 0.5}, "c.yaml")
    with pytest.raises(UserError, match="whole number"):
        oversample(paths, {"highway": True}, "c.yaml")
    with pytest.raises(UserError, match="expected a mapping"):
        oversample(paths, ["intersection"], "c.yaml")


def test_soft_labels_follow_the_paper_over_the_commands_modes():
    modes = torch.tensor([[7, 9, 6, 8, 10, 11]])  # command 1 (STRAIGHT): modes 6-11, the nearest first
    labels = soft_labels(modes, torch.tensor([1]))[0]
    assert labels.shape == (6,)
    assert labels[1] == pytest.approx(0.9, abs=1e-4)
    assert labels[3] == pytest.approx(0.05, abs=1e-4) and labels[0] == pytest.approx(0.05, abs=1e-4)
    assert labels.sum() == pytest.approx(1.0)
    assert labels[2] < 1e-5


def test_mode_loss_ignores_the_modes_of_other_commands():
    """Normalised over the command's six modes, the classification term does not change when the logits of
    the other twelve do: it cannot be lowered by learning the command (the shipped teacher's 0.9997)."""
    torch.manual_seed(0)
    model = make_teacher()
    batch = synthetic_batch()
    out = model(batch)
    cfg = LossConfig()
    _, _, terms = imitation_loss(out, batch, model.planner.anchors, cfg)
    other = torch.ones_like(out["logits"], dtype=torch.bool)
    for row, command in enumerate(batch["command"]):
        other[row, command * 6 : command * 6 + 6] = False
    shifted = dict(out, logits=out["logits"] + 50.0 * other)
    _, _, shifted_terms = imitation_loss(shifted, batch, model.planner.anchors, cfg)
    assert shifted_terms["il_cls"] == pytest.approx(terms["il_cls"], rel=1e-5)


def test_target_modes_stay_inside_the_command():
    anchors = torch.randn(18, 8, 3)
    plan = torch.randn(5, 8, 3)
    command = torch.tensor([0, 1, 2, 1, 0])
    modes = target_modes(anchors, plan, command)
    assert ((modes // 6) == command[:, None]).all()


@pytest.mark.parametrize("classification", ["kl", "focal"])
def test_every_loss_term_finite_and_decreasing_on_a_fixed_batch(classification):
    torch.manual_seed(0)
    model = make_teacher()
    qnets = StatusQNetworks()
    cfg = LossConfig(classification=classification)
    batch = synthetic_batch(16)
    optimizer = torch.optim.Adam(list(model.parameters()) + list(qnets.parameters()), lr=3e-3)
    history = []
    for _ in range(40):
        out = model(batch)
        il, best, terms = imitation_loss(out, batch, model.planner.anchors, cfg)
        rl, rl_terms = qnets.loss(out, batch, cfg, best)
        terms |= rl_terms
        assert all(np.isfinite(v) for v in terms.values())
        history.append(terms)
        optimizer.zero_grad()
        (il + rl).backward()
        optimizer.step()
    for key in ("il_traj", "il_status", "il_cls", "rl_q", "rl_target"):
        assert history[-1][key] < history[0][key], key


def test_plan_brakes_against_the_constant_speed_distance():
    t = torch.arange(1, 9, dtype=torch.float32) * 0.5
    plans = torch.stack([torch.stack([end / 4 * t, torch.zeros(8), torch.zeros(8)], -1) for end in (40.0, 30.0, 0.0)])
    assert plan_brakes(plans, torch.tensor([10.0, 10.0, 0.0])).tolist() == [False, True, False]


def test_plan_launches_only_from_standing():
    t = torch.arange(1, 9, dtype=torch.float32) * 0.5
    plans = torch.stack([torch.stack([end / 4 * t, torch.zeros(8), torch.zeros(8)], -1) for end in (5.0, 2.0, 5.0)])
    assert plan_launches(plans, torch.tensor([0.0, 0.0, 2.0])).tolist() == [True, False, False]


def _brake(batch: dict[str, torch.Tensor]) -> None:
    batch["expert_plan"][:2, :, 0] *= 0.5  # half the constant-speed distance


def _launch(batch: dict[str, torch.Tensor]) -> None:
    batch["status"][:2, STATUS_SPEED] = 0.0  # standing, while the plan drives on


@pytest.mark.parametrize("classification", ["kl", "focal"])
@pytest.mark.parametrize(
    ("field", "mark_first_two"), [("braking_frame_weight", _brake), ("launch_frame_weight", _launch)]
)
def test_frame_weight_scales_only_its_frames(classification, field, mark_first_two):
    torch.manual_seed(0)
    model = make_teacher().eval()
    batch = synthetic_batch(8)
    mark_first_two(batch)
    with torch.no_grad():
        out = model(batch)
    anchors = model.planner.anchors

    def terms(weight: float, rows: slice = slice(None)) -> dict[str, float]:
        frames = {key: value[rows] for key, value in batch.items()}
        outputs = {key: value[rows] for key, value in out.items()}
        cfg = LossConfig(classification=classification, **{field: weight})
        return imitation_loss(outputs, frames, anchors, cfg)[2]

    plain, weighted = terms(1.0), terms(4.0)
    marked, others = terms(1.0, slice(0, 2)), terms(1.0, slice(2, 8))
    for key in ("il_traj", "il_cls"):  # a mean with weight 4 on 2 frames and 1 on 6
        assert plain[key] == pytest.approx((2 * marked[key] + 6 * others[key]) / 8, rel=1e-5)
        assert weighted[key] == pytest.approx((8 * marked[key] + 6 * others[key]) / 14, rel=1e-5)
    assert weighted["il_status"] == pytest.approx(plain["il_status"])


def test_axis_weights_scale_each_axis_of_the_trajectory_error():
    """The trajectory term is the mean over (step, axis) of the weighted errors: a hand-built plan error of
    1 m ahead, 0.5 m left and 0.1 rad on every step gives (1 + 0.5 + 0.1) / 3 plain and (1 + 4 x 0.5 + 2 x
    0.1) / 3 with weights (1, 4, 2); the status and mode terms do not move."""
    model = make_teacher().eval()
    batch = synthetic_batch(4)
    with torch.no_grad():
        out = model(batch)
    anchors = model.planner.anchors
    best = target_modes(anchors, batch["expert_plan"], batch["command"])[:, 0]
    trajectories = out["trajectories"].clone()
    trajectories[torch.arange(4), best] = batch["expert_plan"] + torch.tensor([1.0, 0.5, 0.1])
    out = out | {"trajectories": trajectories}
    plain = imitation_loss(out, batch, anchors, LossConfig())[2]
    weighted = imitation_loss(out, batch, anchors, LossConfig(axis_weights=(1.0, 4.0, 2.0)))[2]
    assert plain["il_traj"] == pytest.approx(1.6 / 3, rel=1e-5)
    assert weighted["il_traj"] == pytest.approx(3.2 / 3, rel=1e-5)
    assert weighted["il_status"] == plain["il_status"] and weighted["il_cls"] == plain["il_cls"]


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (
            {"loss": {"braking_frame_weight": "four"}},
            "loss.braking_frame_weight.: Input should be a valid number",
        ),
        (
            {"loss": {"braking_frame_weight": float("nan")}},
            "loss.braking_frame_weight.: Input should be a finite",
        ),
        ({"loss": {"braking_frame_weight": 0}}, "field 'loss.braking_frame_weight': Input should be greater than 0"),
        ({"loss": {"launch_frame_weight": 0}}, "field 'loss.launch_frame_weight': Input should be greater than 0"),
        ({"loss": {"rl_weight": -1.0}}, "field 'loss.rl_weight': Input should be greater than or equal to 0"),
        ({"loss": {"classification": "ce"}}, "field 'loss.classification': Input should be 'kl' or 'focal'"),
        ({"model": {"dim": 30, "heads": 4}}, r"field 'model': dim \(30\) must be a multiple of heads \(4\)"),
        ({"vocabulary": "stop"}, "field 'vocabulary': Input should be 'init', 'kmeans' or 'standstill', got 'stop'"),
        ({"vocabulary": "init"}, "vocabulary: 'init' needs an 'init' weights file"),
        ({"history_dropout": 1.0}, "field 'history_dropout': Input should be less than 1"),
        ({"history_dropout": -0.1}, "field 'history_dropout': Input should be greater than or equal to 0"),
        ({"history_dropout": "half"}, "field 'history_dropout': Input should be a valid number, got 'half'"),
        ({"history_dropuot": 0.5}, "field 'history_dropuot': unknown key; valid keys here: .*history_dropout"),
    ],
)
def test_bad_fields_are_user_errors_before_any_work(tmp_path, fields, message):
    from agents.distilldrive.train import train_teacher

    config = {"data": [], "output": str(tmp_path / "t.safetensors"), "epochs": 1, "batch_size": 8, "seed": 0}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(config | fields))
    with pytest.raises(UserError, match=message):
        train_teacher(tmp_path / "bad.yaml", tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_past_motion_dropout_hides_only_the_past_and_the_decoder_ignores_it():
    from agents.distilldrive.train import drop_past_motion

    history = synthetic_batch(64)["ego_history"]
    history[..., -1] = 1.0  # every frame valid
    assert drop_past_motion(history, 0.0, torch.Generator().manual_seed(0)) is history
    dropped = drop_past_motion(history, 0.5, torch.Generator().manual_seed(0))
    hidden = (dropped[:, :-1] == 0).all(dim=(1, 2))
    assert 16 < hidden.sum() < 48  # about half of the 64 frames
    assert torch.equal(dropped[~hidden], history[~hidden])
    assert torch.equal(dropped[:, -1], history[:, -1])  # the current frame always stays
    # hidden frames are padding: what they held no longer reaches the plan
    model = make_teacher().eval()
    batch = synthetic_batch(64) | {"ego_history": dropped}
    moved = dropped.clone()
    moved[hidden, :-1, :5] = 7.0
    with torch.no_grad():
        a, b = model(batch)["trajectories"], model(batch | {"ego_history": moved})["trajectories"]
    assert torch.allclose(a, b, atol=1e-5)


def test_weights_load_without_pickle_and_bad_files_are_user_errors(tmp_path):
    from agents.distilldrive.train import save_weights

    model = make_teacher()
    path = tmp_path / "t.safetensors"
    save_weights(model, path, {"kind": "teacher", "model": {"dim": 32, "heads": 2}})
    state, metadata = load_weights(path)
    assert metadata["kind"] == "teacher" and "planner.anchors" in state
    with pytest.raises(UserError, match="not found"):
        load_weights(tmp_path / "missing.safetensors")
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"\x00" * 64)
    with pytest.raises(UserError, match="not a valid safetensors"):
        load_weights(corrupt)
    foreign = tmp_path / "ppo.safetensors"  # e.g. the PPO agent's weights handed to the teacher
    save_weights(model, foreign, {"algorithm": "ppo"})
    with pytest.raises(UserError, match="not a teacher, student or ego-mlp weights file"):
        load_model(foreign)


def _shipped_files(recipe: Path) -> list[tuple[str, dict]]:
    """(weights file, the config it must record) of each file the recipe writes under agents/weights/: one, or
    one per round of a schedule (a second training seed keeps its weights in its run_dir)."""
    from agents.distilldrive.teacher_schedule import TeacherSchedule, is_schedule, round_recipes
    from simbench.recipe import read_recipe, validate_config

    config = read_recipe(recipe)
    if recipe.stem.startswith("teacher") and is_schedule(config):  # the teacher's schedule: each round's own recipe
        rounds = round_recipes(validate_config(TeacherSchedule, config, str(recipe)), str(recipe), None)
        files = [(round_recipe.output, round_config) for round_recipe, round_config in rounds]
    else:
        files = [(config["output"], config)]
    return [(output, config) for output, config in files if Path(output).parts[:2] == ("agents", "weights")]


SHIPPED = [
    pytest.param(output, config, id=f"{recipe.stem}:{Path(output).stem}")
    for recipe in sorted((Path(__file__).parents[1] / "configs").glob("*.yaml"))
    if recipe.name != "ppo.yaml"
    for output, config in _shipped_files(recipe)
]


@pytest.mark.parametrize(("output", "config"), SHIPPED)
def test_shipped_weights_were_trained_by_their_committed_recipe(output, config):
    """The config each shipped file records equals the committed recipe (or schedule round) that names it as
    output, apart from where that run wrote or read its files: editing a recipe without retraining its weights
    fails here."""
    from simbench.checkpoints import load_metadata

    recorded = load_metadata(Path(__file__).parents[1] / output)["config"]

    def essence(c: dict) -> dict:  # one data folder may be written as the folder alone
        where = ("output", "run_dir", "data_from")  # where a run wrote its files, or read another run's
        return {k: [v] if k == "data" and isinstance(v, str) else v for k, v in c.items() if k not in where}

    assert essence(recorded) == essence(config)


def test_collect_train_run_pipeline(tmp_path, monkeypatch):
    from simbench.collect import collect
    from simbench.runner import Job, run_episode
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    manifest = collect(["tests/data/merge-short.yaml"], 2, 0, tmp_path / "data", noise_fraction=0.5)
    assert manifest["frames"] > 10 and len(manifest["shards"]) == 2
    shard = np.load(tmp_path / "data" / manifest["shards"][0])
    assert shard["bev"].shape[1:] == (11, 128, 128) and shard["expert_plan"].shape[1:] == (8, 3)
    again = collect(["tests/data/merge-short.yaml"], 2, 0, tmp_path / "data")  # resumes: nothing to redo
    assert again["frames"] == manifest["frames"]

    dagger = collect(["tests/data/merge-short.yaml"], 2, 2, tmp_path / "dagger", driver="constant-velocity")
    assert dagger["scenarios"]["merge-short"]["driver"] == "constant-velocity"

    config = {
        "data": [str(tmp_path / "data"), str(tmp_path / "dagger")],
        "output": str(tmp_path / "teacher.safetensors"),
        "run_dir": str(tmp_path / "run"),
        "epochs": 1,
        "batch_size": 8,
        "seed": 0,
        "validation_share": 0.5,
        "model": {"dim": 16, "heads": 2},
    }
    (tmp_path / "teacher.yaml").write_text(yaml.safe_dump(config))
    load_trainer("teacher")(tmp_path / "teacher.yaml", None)
    metadata = load_weights(tmp_path / "teacher.safetensors")[1]
    assert metadata["train_frames"] + metadata["val_frames"] == manifest["frames"] + dagger["frames"]
    log = (tmp_path / "run" / "log.csv").read_text()
    assert "val_l2_3s" in log and "val_collision_rate" in log

    # a later DAgger round fine-tunes this one: it starts from these weights and keeps this vocabulary,
    # though its data alone would give another one; at a vanishing learning rate it barely moves
    finetune = {"init": config["output"], "output": str(tmp_path / "finetuned.safetensors"), "lr": 1e-9}
    (tmp_path / "finetune.yaml").write_text(yaml.safe_dump(config | finetune | {"data": [str(tmp_path / "dagger")]}))
    load_trainer("teacher")(tmp_path / "finetune.yaml", None)
    before = load_weights(tmp_path / "teacher.safetensors")[0]
    after = load_weights(tmp_path / "finetuned.safetensors")[0]
    assert torch.equal(before["planner.anchors"], after["planner.anchors"])
    assert all(torch.allclose(before[name], after[name], atol=1e-6) for name in before)
    assert not all(torch.equal(before[name], after[name]) for name in before)
    # or it keeps the weights and takes a standstill vocabulary built from its own data
    (tmp_path / "standstill.yaml").write_text(yaml.safe_dump(config | finetune | {"vocabulary": "standstill"}))
    load_trainer("teacher")(tmp_path / "standstill.yaml", None)
    rebuilt = load_weights(tmp_path / "finetuned.safetensors")[0]
    assert torch.equal(rebuilt["planner.anchors"][::6], torch.zeros(3, 8, 3))
    assert not torch.equal(rebuilt["planner.anchors"], before["planner.anchors"])
    assert all(torch.allclose(before[name], rebuilt[name], atol=1e-6) for name in before if name != "planner.anchors")
    (tmp_path / "wider.yaml").write_text(yaml.safe_dump(config | {"init": config["output"], "model": {"dim": 32}}))
    with pytest.raises(UserError, match="not a teacher with this config's 'model' section"):
        load_trainer("teacher")(tmp_path / "wider.yaml", None)

    monkeypatch.setenv("SIMBENCH_TEACHER_WEIGHTS", str(tmp_path / "teacher.safetensors"))
    record = run_episode(Job("teacher", "tests/data/merge-short.yaml", 5))
    assert record["failure"] is None and record["steps"] > 0
    assert json.loads(json.dumps(record))["agent"] == "teacher"


def test_dagger_executes_the_driver_and_labels_with_the_expert(tmp_path, monkeypatch):
    from simbench.collect import collect_episode
    from simbench.scenario import load_scenario

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    spec = load_scenario("tests/data/merge-short.yaml")
    own = collect_episode(spec, 3, "pdm-closed", noisy=False)
    dagger = collect_episode(spec, 3, "pdm-closed", noisy=False, driver="constant-velocity")
    np.testing.assert_allclose(dagger["expert_plan"][0], own["expert_plan"][0], atol=1e-6)  # same start, same label
    speed = dagger["status"][:, 6]
    driven = dagger["ego_future"][..., 0] / (0.5 * np.arange(1, 9))  # mean speed up to each future pose
    valid = dagger["ego_future_valid"]
    np.testing.assert_allclose(driven[valid], np.broadcast_to(speed[:, None], driven.shape)[valid], rtol=0.02)
    assert np.abs(dagger["ego_future"][..., 2][valid]).max() < 1e-3  # constant velocity never turns


@pytest.mark.parametrize("agent", ["teacher", "teacher-rescore", "teacher-bc", "ego-mlp"])
def test_shipped_weights_drive_an_episode(agent, tmp_path, monkeypatch):
    from simbench.runner import Job, run_episode

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("SIMBENCH_TEACHER_WEIGHTS", raising=False)
    record = run_episode(Job(agent, "tests/data/merge-short.yaml", 0))
    assert record["failure"] is None, record["failure"]
    assert record["progress_m"] > 50.0  # it drives: 6 s at about 25 m/s


def tiny_schedule(tmp_path: Path, **changes) -> Path:
    """A two-round DAgger schedule on the 6-second merge: the expert drives round 0, round 0's teacher round 1."""
    schedule = {
        "run_dir": "runs/teacher",
        "scenarios": [str(Path(__file__).parent / "data" / "merge-short.yaml")],
        "workers": 1,
        "train": {"seed": 0, "epochs": 1, "batch_size": 8, "validation_share": 0.5, "model": {"dim": 16, "heads": 2}},
        "rounds": [
            {
                "output": "weights/round0.safetensors",
                "collect": [{"out": "data/expert", "driver": "expert", "episodes": 2, "first_seed": 0}],
            },
            {
                "output": "weights/round1.safetensors",
                "fine_tune": True,
                "train": {"lr": 1e-4},
                "collect": [{"out": "data/dagger", "driver": "learner", "episodes": 2, "first_seed": 2}],
            },
        ],
    } | changes
    path = tmp_path / "schedule.yaml"
    path.write_text(yaml.safe_dump(schedule))
    return path


def test_teacher_schedule_collects_trains_and_resumes_round_by_round(tmp_path, monkeypatch):
    """One file runs the DAgger rounds: round 1's data is driven by round 0's weights, round 1 fine-tunes them on
    both folders, each round records the recipe a file of its own would hold; a rerun trains nothing, a lost
    round is trained again alone (its folders kept), and --out runs everything anew under another folder."""
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)  # the schedule's paths are relative to the current folder
    schedule = tiny_schedule(tmp_path)
    train = load_trainer("teacher")
    train(schedule, None)
    manifest = json.loads(Path("data/dagger/manifest.json").read_text())
    assert manifest["scenarios"]["merge-short"]["driver"] == "teacher"
    first, second = load_weights(Path("weights/round0.safetensors")), load_weights(Path("weights/round1.safetensors"))
    assert second[1]["config"]["init"] == "weights/round0.safetensors" and "init" not in first[1]["config"]
    assert second[1]["config"]["data"] == ["data/expert", "data/dagger"] and second[1]["config"]["lr"] == 1e-4
    assert torch.equal(first[0]["planner.anchors"], second[0]["planner.anchors"])  # fine-tuned: same vocabulary
    assert Path("runs/teacher/round1/log.csv").exists()

    before = {p: p.read_bytes() for p in Path("weights").iterdir()}
    train(schedule, None)  # every round's file exists: nothing to do
    assert {p: p.read_bytes() for p in Path("weights").iterdir()} == before
    Path("weights/round1.safetensors").unlink()
    shards = sorted(Path("data").rglob("*.npz"))
    train(schedule, None)  # round 1 only, on the folders already there
    assert Path("weights/round0.safetensors").read_bytes() == before[Path("weights/round0.safetensors")]
    assert Path("weights/round1.safetensors").exists() and sorted(Path("data").rglob("*.npz")) == shards

    train(schedule, tmp_path / "anew")
    assert load_weights(tmp_path / "anew/weights/round1.safetensors")[1]["config"]["init"] == str(
        tmp_path / "anew/weights/round0.safetensors"
    )


def test_a_round_that_drops_the_earlier_folders_trains_and_collects_only_its_own(tmp_path, monkeypatch):
    """A round under a new expert reads only the folders from it on: its recipe records them alone, and a run
    that has to train it collects no earlier folder, even where they are missing."""
    from simbench.training import load_trainer

    monkeypatch.setenv("SIMBENCH_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    schedule = yaml.safe_load(tiny_schedule(tmp_path).read_text())
    schedule["rounds"][1] |= {"drop_earlier_folders": True}
    (tmp_path / "schedule.yaml").write_text(yaml.safe_dump(schedule))
    train = load_trainer("teacher")
    train(tmp_path / "schedule.yaml", None)
    assert load_weights(Path("weights/round1.safetensors"))[1]["config"]["data"] == ["data/dagger"]

    shutil.rmtree("data")
    Path("weights/round1.safetensors").unlink()
    train(tmp_path / "schedule.yaml", None)  # round 1 again: its own folder collected, round 0's not
    assert Path("weights/round1.safetensors").exists()
    assert Path("data/dagger/manifest.json").exists() and not Path("data/expert").exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"rounds": [{"output": "w.safetensors", "fine_tune": True, "collect": []}]}, "round 0 has no round before"),
        ({"train": {"seed": 0, "epochs": 1, "batch_size": 8, "data": "elsewhere"}}, "'data' is set by the schedule"),
        ({"rounds": [{"output": "w.safetensors", "collect": []}]}, r"rounds\[0\]: no folder collected yet"),
        ({"train": {"seed": 0, "epochs": 1, "batch_size": 8, "epoch": 3}}, r"rounds\[0\]: field 'epoch': unknown key"),
    ],
)
def test_a_bad_schedule_stops_before_any_work(tmp_path, monkeypatch, change, message):
    from simbench.training import load_trainer

    monkeypatch.chdir(tmp_path)
    with pytest.raises(UserError, match=message):
        load_trainer("teacher")(tiny_schedule(tmp_path, **change), None)
    assert not Path("data").exists() and not Path("weights").exists()


def test_a_schedule_whose_weights_cannot_be_written_fails_before_collecting(tmp_path, monkeypatch):
    from simbench.training import load_trainer

    monkeypatch.chdir(tmp_path)
    Path("blocker").write_text("a file where round 1's weights folder should be")
    schedule = yaml.safe_load(tiny_schedule(tmp_path).read_text())
    schedule["rounds"][1]["output"] = "blocker/round1.safetensors"
    (tmp_path / "schedule.yaml").write_text(yaml.safe_dump(schedule))
    with pytest.raises(UserError, match=r"rounds\[1\]: field 'output': cannot create the folder blocker"):
        load_trainer("teacher")(tmp_path / "schedule.yaml", None)
    assert not Path("data").exists()  # round 0 collected nothing: the check came first
