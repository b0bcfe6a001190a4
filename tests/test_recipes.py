"""Training recipes are strict: every shipped one loads, and a typo'd key, a wrong type or an out-of-range value
stops `simbench train` with exit 2, naming the file and the field, before any work."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from simbench.cli import app
from simbench.errors import UserError
from simbench.recipe import load_config, read_recipe

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def trainer_of(config: Path) -> str:
    if config.stem in ("ppo", "ego-mlp"):
        return config.stem
    return "student" if config.stem.startswith("student") else "teacher"


def recipe_of(trainer: str) -> type:
    from agents.distilldrive.recipes import EgoMLPRecipe, TeacherRecipe
    from agents.distilldrive.student_train import StudentRecipe
    from agents.ppo import PPORecipe

    recipes = {"teacher": TeacherRecipe, "ego-mlp": EgoMLPRecipe, "ppo": PPORecipe, "student": StudentRecipe}
    return recipes[trainer]


ABLATIONS = sorted((CONFIGS / "ablations").glob("*.yaml"))


@pytest.mark.parametrize(
    "config",
    sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "ablations").rglob("*.yaml")),
    ids=lambda p: str(p.relative_to(CONFIGS)),
)
def test_every_shipped_recipe_loads(config):
    from agents.distilldrive.teacher_schedule import TeacherSchedule, is_schedule, round_recipes

    trainer = "student" if "ablations" in config.parts else trainer_of(config)
    schedule = trainer == "teacher" and is_schedule(read_recipe(config))  # the teacher's DAgger rounds
    recipe = load_config(TeacherSchedule if schedule else recipe_of(trainer), config)
    assert recipe.model_dump(exclude_unset=True).keys() == read_recipe(config).keys()
    if schedule:
        assert len(round_recipes(recipe, str(config), None)) == len(recipe.rounds)  # each round's recipe validates


def test_each_student_ablation_switches_off_what_its_name_says():
    """A row's recipe keeps the full row's data and schedule, its own paths, and only the terms its name lists."""
    from agents.distilldrive.student_train import StudentRecipe

    full = load_config(StudentRecipe, CONFIGS / "ablations" / "kd-gen-rl.yaml")
    assert full.data_from == "runs/student-round16" and all(spec.driver == "none" for spec in full.rounds)
    outputs = set()
    for config in ABLATIONS:
        row = load_config(StudentRecipe, config)
        assert row.output == f"agents/weights/student-abl-{config.stem}.safetensors"
        assert row.run_dir == f"runs/ablations/{config.stem}"
        outputs.add(row.output)
        assert row.rounds == full.rounds and row.data_from == full.data_from
        terms = set(config.stem.split("-"))
        if config.stem in ("none", "kd", "gen", "rl", "kd-gen", "kd-rl", "gen-rl", "kd-gen-rl"):
            assert (row.distill.kd_weight > 0) == ("kd" in terms)
            assert row.model.generative == ("gen" in terms)
            assert (row.loss.rl_weight > 0) == ("rl" in terms)
        elif config.stem.startswith("kd-"):  # the distillation terms alone and in pairs, the rest as the full row
            weights = {"en": row.distill.instance_weight, "de": row.distill.decoder_weight}
            weights["cls"] = row.distill.classification_weight
            assert {term for term, weight in weights.items() if weight > 0} == terms - {"kd"}
            assert row.model.generative and row.loss.rl_weight > 0
        else:
            assert (row.model.zeta, row.distill.hungarian) == {"zeta1": (1.0, True), "no-hungarian": (0.5, False)}[
                config.stem
            ]
    assert len(outputs) == len(ABLATIONS)


def test_every_registered_student_ablation_ships_the_weights_its_recipe_trains():
    from agents.distilldrive.agent import WEIGHTS
    from simbench.agent import load_agent_class, registered_agents

    rows = [name for name in registered_agents() if name.startswith("student-abl-")]
    assert sorted(rows) == sorted(f"student-abl-{config.stem}" for config in ABLATIONS)  # every row is an agent
    for name in rows:
        agent = load_agent_class(name)
        recipe = read_recipe(CONFIGS.parent / agent.recipe)
        assert agent.name == name and recipe["output"] == f"agents/weights/{agent.weights_file}"
        assert (WEIGHTS / agent.weights_file).exists(), f"{name}: no shipped weights"


def test_a_recipe_extends_its_base_key_by_key(tmp_path):
    (tmp_path / "base.yaml").write_text("seed: 0\nmodel: {dim: 64, layers: 2}\nrounds: [1, 2, 3]\n")
    (tmp_path / "seed1.yaml").write_text("extends: base.yaml\nseed: 1\nmodel: {layers: 4}\nrounds: [9]\n")
    (tmp_path / "deeper.yaml").write_text("extends: seed1.yaml\nmodel: {dim: 32}\n")
    assert read_recipe(tmp_path / "seed1.yaml") == {"seed": 1, "model": {"dim": 64, "layers": 4}, "rounds": [9]}
    assert read_recipe(tmp_path / "deeper.yaml") == {"seed": 1, "model": {"dim": 32, "layers": 4}, "rounds": [9]}


@pytest.mark.parametrize(
    "text, words",
    [
        ("extends: a.yaml\n", "a cycle"),
        ("extends: missing.yaml\n", "no such file"),
        ("extends: [b.yaml]\n", "expected the file name"),
    ],
)
def test_a_bad_extends_names_the_file(tmp_path, text, words):
    (tmp_path / "a.yaml").write_text(text)
    with pytest.raises(UserError, match=words):
        read_recipe(tmp_path / "a.yaml")


@pytest.mark.parametrize("recipe", ["student", "student-il", "student-round16", "student-il-round16"])
def test_the_second_training_seed_differs_from_its_recipe_only_in_seed_and_paths(recipe):
    base, seed1 = read_recipe(CONFIGS / f"{recipe}.yaml"), read_recipe(CONFIGS / f"{recipe}-seed1.yaml")
    differing = {key for key in base.keys() | seed1.keys() if base.get(key) != seed1.get(key)}
    assert differing == {"seed", "output", "run_dir"}


@pytest.mark.parametrize("suffix", ["", "-round16"])
def test_the_imitation_arm_shares_its_students_schedule_raster_vocabulary_and_trajectory_loss(suffix):
    student = read_recipe(CONFIGS / f"student{suffix}.yaml")
    imitation = read_recipe(CONFIGS / f"student-il{suffix}.yaml")
    for key in ("teacher", "expert", "scenarios", "seed", "batch_size", "bev", "rounds", "validation_share"):
        assert imitation[key] == student[key], key
    assert imitation["loss"].get("axis_weights") == student["loss"].get("axis_weights")
    assert imitation["distill"]["kd_weight"] == 0 and imitation["loss"]["rl_weight"] == 0
    assert not imitation["model"]["generative"] and student["model"]["generative"]


def test_the_shipped_student_differs_from_the_round16_recipe_in_teacher_and_lateral_weights():
    """The shipped recipe is the round-16 one with the shipped teacher and the lateral weights, and nothing else."""
    shipped, round16 = read_recipe(CONFIGS / "student.yaml"), read_recipe(CONFIGS / "student-round16.yaml")
    differing = {key for key in shipped.keys() | round16.keys() if shipped.get(key) != round16.get(key)}
    assert differing == {"teacher", "loss", "output", "run_dir"}
    assert shipped["loss"] == round16["loss"] | {"axis_weights": [1.0, 3.0, 3.0]}


@pytest.mark.parametrize(
    "recipe, change, field, words",
    [
        ("teacher-focal", {"history_dropuot": 0.5}, "history_dropuot", "unknown key"),
        ("teacher-focal", {"epochs": "10"}, "epochs", "valid integer"),
        ("teacher-focal", {"validation_share": 1.5}, "validation_share", "less than 1"),
        ("teacher-focal", {"loss": {"gamma": 2.0}}, "loss.gamma", "less than or equal to 1"),
        ("ego-mlp", {"hidden": 0}, "hidden", "greater than 0"),
        ("ppo", {"ppo": {"learning_rat": 0.1}}, "ppo.learning_rat", "unknown key"),
        ("ppo", {"n_envs": 1.5}, "n_envs", "valid integer"),
        ("ppo", {"vec_env": "ray"}, "vec_env", "'subproc' or 'dummy'"),
    ],
)
def test_a_bad_field_exits_2_naming_the_file_and_the_field(tmp_path, recipe, change, field, words):
    config = yaml.safe_load((CONFIGS / f"{recipe}.yaml").read_text()) | change
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    out = tmp_path / "out"
    trainer = trainer_of(CONFIGS / f"{recipe}.yaml")
    result = CliRunner().invoke(app, ["train", trainer, "-c", str(path), "--out", str(out)])  # in-process: fast
    assert result.exit_code == 2, result.output
    assert f"{path}: field '{field}'" in result.stderr and words in result.stderr, result.stderr
    assert isinstance(result.exception, SystemExit) and not out.exists()
