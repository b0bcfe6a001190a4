"""The teacher's whole DAgger schedule in one recipe (`simbench train teacher -c configs/teacher.yaml`).

Read top to bottom: schedule -> each round's training recipe -> rounds. Round k collects its folders (the
expert drives round 0; later rounds the teacher of round k-1 drives and the expert labels every frame it
visits), then trains on every folder collected so far, from scratch or fine-tuning round k-1's weights,
with round 0's training recipe as each round's `train` section has changed it up to round k. A round may
drop the earlier folders (when a new expert labels its data, the old labels would contradict it); the rounds
after it then read the folders from it on. Each round writes its own weights file. A round whose file exists
is done, so an interrupted run resumes at the first missing file; the earlier folders that a round to train
reads are collected again (by their own drivers, whose weights exist) where missing. With --out every path
of the schedule (folders, weights, logs) moves under that folder: a run from scratch beside the shipped files.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Literal

from pydantic import NonNegativeInt, PositiveInt, model_validator

from agents.distilldrive.agent import TEACHER_WEIGHTS_VARIABLE
from agents.distilldrive.recipes import Share, TeacherRecipe
from agents.distilldrive.train import _output_folders, _progress, collect_with_progress, fit_teacher
from simbench.errors import UserError, make_folder
from simbench.recipe import Recipe, merge_sections, validate_config

SET_BY_THE_SCHEDULE = ("data", "output", "run_dir", "init")


def is_schedule(config: Any) -> bool:
    """Whether a teacher recipe, as read, is a schedule of rounds (configs/teacher.yaml) rather than one run."""
    return isinstance(config, dict) and "rounds" in config


class TeacherCollection(Recipe):
    """One `simbench collect` of a round: into which folder, who drives, which seeds."""

    out: str  # each folder is split into training and validation on its own
    driver: Literal["expert", "learner"]  # learner: the teacher of the round before
    scenarios: list[str] | None = None  # default: the schedule's
    episodes: PositiveInt  # per scenario
    first_seed: NonNegativeInt
    noise_fraction: Share = 0.0  # share of episodes with control noise (recovery data)


class TeacherRound(Recipe):
    output: str  # this round's weights (the last round's is the shipped teacher)
    collect: list[TeacherCollection] = []
    fine_tune: bool | None = None  # start from the round before's weights; None: as the round before (round 0: no)
    drop_earlier_folders: bool = False  # train on the folders from this round on only (e.g. labelled by a new expert)
    train: dict[str, Any] = {}  # training-recipe fields that change from this round on


class TeacherSchedule(Recipe):
    run_dir: str  # round k's training log and checkpoints go to run_dir/round<k>
    expert: str = "pdm-closed"
    scenarios: list[str]
    workers: PositiveInt = 2  # collection processes
    train: dict[str, Any]  # round 0's training recipe: the fields of `simbench train teacher` but data, output, ...
    rounds: list[TeacherRound]

    @model_validator(mode="after")
    def _rounds_can_run(self) -> TeacherSchedule:
        if not self.rounds:
            raise ValueError("rounds: at least one round")
        first = self.rounds[0]
        if first.fine_tune or any(c.driver == "learner" for c in first.collect):
            raise ValueError("rounds: round 0 has no round before it to fine-tune or to drive ('learner')")
        sections = [("train", self.train)] + [(f"rounds[{k}].train", spec.train) for k, spec in enumerate(self.rounds)]
        for where, section in sections:
            for key in SET_BY_THE_SCHEDULE:
                if key in section:
                    raise ValueError(f"{where}: '{key}' is set by the schedule (the round's folders and weights)")
        return self


def round_recipes(schedule: TeacherSchedule, source: str, root: Path | None) -> list[tuple[TeacherRecipe, dict]]:
    """Every round's training recipe, validated, and the config it records: what a recipe file of that round
    alone would hold (data: every folder collected so far). root: the folder every relative path moves under."""
    settings: dict[str, Any] = dict(schedule.train)
    folders: list[str] = []
    fine_tune, previous = False, None
    recipes = []
    for k, spec in enumerate(schedule.rounds):
        settings = merge_sections(settings, spec.train)
        folders = [] if spec.drop_earlier_folders else folders
        folders += [_moved(c.out, root) for c in spec.collect]
        fine_tune = fine_tune if spec.fine_tune is None else spec.fine_tune
        if not folders:
            raise UserError(f"{source}: rounds[{k}]: no folder collected yet to train on")
        config = settings | {"data": list(folders), "output": _moved(spec.output, root)}
        config["run_dir"] = _moved(f"{schedule.run_dir}/round{k}", root)
        if fine_tune:
            config["init"] = previous
        recipes.append((validate_config(TeacherRecipe, config, f"{source}: rounds[{k}]"), config))
        previous = config["output"]
    return recipes


def _moved(path: str, root: Path | None) -> str:
    """A recipe path (relative to the current folder) under root, where --out gave one."""
    return path if root is None or Path(path).is_absolute() else str(root / path)


def train_schedule(config: dict, config_path: Path, out: Path | None) -> None:
    """Run the schedule read from config_path (config: as read), from its first round without a weights file."""
    # -- schedule, every round's recipe and the folders of the rounds to train, checked before any work --------
    schedule = validate_config(TeacherSchedule, config, str(config_path))
    recipes = round_recipes(schedule, str(config_path), out)
    missing = [k for k, (recipe, _) in enumerate(recipes) if not Path(recipe.output).exists()]
    if not missing:
        print(f"{config_path}: every round's weights exist (the last: {recipes[-1][0].output}); nothing to train")
        print("  (pass --out FOLDER to run the whole schedule from scratch there)")
        return
    run_dirs = {
        k: _output_folders(recipes[k][0], f"{config_path}: rounds[{k}]", None, schedule.run_dir) for k in missing
    }
    needed = {folder for k in missing for folder in recipes[k][0].data}  # the folders the rounds to train read

    # -- rounds -----------------------------------------------------------------------------------------------
    for k, (spec, (recipe, round_config)) in enumerate(zip(schedule.rounds, recipes)):
        if k > missing[-1]:
            break
        collections = [c for c in spec.collect if _moved(c.out, out) in needed]
        if k not in missing and not collections:
            continue
        started = time.perf_counter()
        driver_weights = recipes[k - 1][0].output if k else None
        with _progress() as progress:
            for collection in collections:
                driver = None if collection.driver == "expert" else "teacher"
                collect_with_progress(
                    collection.scenarios or schedule.scenarios,
                    collection.episodes,
                    collection.first_seed,
                    make_folder(Path(_moved(collection.out, out)), f"{config_path}: rounds[{k}].collect.out"),
                    progress,
                    expert=schedule.expert,
                    driver=driver,
                    noise_fraction=collection.noise_fraction,
                    workers=schedule.workers,
                    environment={TEACHER_WEIGHTS_VARIABLE: driver_weights} if driver else {},
                )
        collected_s = time.perf_counter() - started
        if k not in missing:
            print(f"round {k}: {recipe.output} exists; its folders are there for the rounds after it")
            continue
        fit_teacher(recipe, round_config, run_dirs[k], f"{config_path}: rounds[{k}]")
        print(
            f"round {k}: collected in {collected_s:.0f} s, {time.perf_counter() - started:.0f} s in all; "
            f"wrote {recipe.output}"
        )
