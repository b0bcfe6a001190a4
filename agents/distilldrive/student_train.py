"""Online distillation of the student (`simbench train student -c configs/student.yaml`).

Read top to bottom: recipe -> teacher and vocabulary -> rounds. Each round collects episodes (the expert
drives the first round; later rounds the current student drives while the expert labels every frame it
visits), then trains on all the rounds' data so far, then writes a checkpoint. A run that stops resumes
at the first round without a checkpoint; each round reseeds from (seed, round), so a resumed run trains
exactly as an uninterrupted one. A recipe with `data_from` collects nothing: it trains from scratch on the
rounds another run collected (the ablations: every row on the same frames).
"""

from __future__ import annotations

import csv
import dataclasses
import time
from dataclasses import asdict
from pathlib import Path
from typing import Literal

import torch
from pydantic import NonNegativeInt, PositiveFloat, PositiveInt, model_validator
from pydantic.dataclasses import dataclass as pydantic_dataclass

from agents.distilldrive.agent import STUDENT_WEIGHTS_VARIABLE, load_model, load_weights
from agents.distilldrive.data import StudentFrames, shard_paths, split
from agents.distilldrive.distill import (
    DecoderAdapter,
    DistillConfig,
    agents_in_raster,
    classification_distillation,
    decoder_distillation,
    instance_distillation,
    match,
    matched_futures,
    perception_loss,
    target_boxes,
)
from agents.distilldrive.losses import LossConfig, StatusQNetworks, imitation_loss
from agents.distilldrive.recipes import Share
from agents.distilldrive.student import Student, StudentConfig
from agents.distilldrive.train import (
    _progress,
    accumulate,
    collect_with_progress,
    open_loop_metrics,
    save_state,
    seed_everything,
    select_modes,
    step,
)
from simbench.errors import UserError, make_folder
from simbench.observe.bev import BevConfig
from simbench.recipe import Recipe, read_recipe, validate_config
from simbench.scenario import load_scenario


@pydantic_dataclass(frozen=True)
class RasterConfig:
    """The `bev` section: the raster the student is trained on and renders at run time (stored with it)."""

    size: PositiveInt = 96
    resolution: PositiveFloat = 0.75
    ego_offset: float = 0.27

    def bev_config(self) -> BevConfig:
        return BevConfig(self.size, self.resolution, self.ego_offset)


class CollectionRound(Recipe):
    """One round of the schedule: who drives (or nobody: a round that only trains), which seeds, how long
    to train afterwards, and optionally the ego memory the student uses from this round on."""

    driver: Literal["expert", "learner", "none"]  # learner: the student as trained so far; none: no collection
    episodes: NonNegativeInt = 0  # per scenario
    first_seed: NonNegativeInt = 0
    noise_fraction: Share = 0.0  # share of episodes with control noise (recovery data)
    epochs: PositiveInt
    lr: PositiveFloat = 1e-3
    ego_memory: Literal["speed", "status"] | None = None  # None: keep the model's (or an earlier round's)

    @model_validator(mode="after")
    def _episodes_match_the_driver(self) -> CollectionRound:
        if (self.driver == "none") != (self.episodes == 0):
            raise ValueError("episodes: a round with driver 'none' collects 0 episodes, any other round at least 1")
        return self


class StudentRecipe(Recipe):
    output: str
    run_dir: str  # round data, checkpoints and the log: what a resumed run continues from
    teacher: str  # the frozen teacher: distillation targets and the 18-mode vocabulary (both arms use it)
    expert: str = "pdm-closed"
    scenarios: list[str]
    seed: NonNegativeInt
    batch_size: PositiveInt = 64
    threads: PositiveInt = 2
    workers: PositiveInt = 2  # collection processes
    validation_share: Share = 0.1
    bev: RasterConfig = RasterConfig()
    # A finished run's folder (e.g. runs/student): its rounds' shards are this run's data, and no round collects.
    data_from: str | None = None
    model: StudentConfig = StudentConfig()
    loss: LossConfig = LossConfig()
    distill: DistillConfig = DistillConfig()
    rounds: list[CollectionRound]

    @model_validator(mode="after")
    def _first_round_is_the_experts(self) -> StudentRecipe:
        if not self.rounds:
            raise ValueError("rounds: at least one round")
        if self.data_from is not None:
            if any(spec.driver != "none" for spec in self.rounds):
                raise ValueError("rounds: with data_from every round's driver must be 'none' (that run has the data)")
        elif self.rounds[0].driver != "expert":
            raise ValueError("rounds: the first round's driver must be 'expert' (no student exists yet)")
        return self


class Trainer:
    """The student, its training-only modules (Q networks, adapter) and one round's optimisation."""

    def __init__(self, recipe: StudentRecipe, anchors: torch.Tensor) -> None:
        self.recipe = recipe
        self.student = Student(recipe.model, anchors, recipe.bev.size)
        self.qnets = StatusQNetworks() if recipe.loss.rl_weight > 0 else None
        uses_adapter = recipe.distill.uses_teacher and recipe.distill.decoder_weight > 0
        self.adapter = DecoderAdapter(recipe.model.planner.dim) if uses_adapter else None

    def use_ego_memory(self, kind: str) -> None:
        """Switch the student's ego memory (no parameter changes: the memory is an input of the planner)."""
        self.student.cfg = dataclasses.replace(self.student.cfg, ego_memory=kind)

    def modules(self) -> dict[str, torch.nn.Module]:
        return {
            name: m for name, m in (("student", self.student), ("qnets", self.qnets), ("adapter", self.adapter)) if m
        }

    def parameters(self) -> list[torch.nn.Parameter]:
        return [p for module in self.modules().values() for p in module.parameters()]

    def state(self) -> dict[str, torch.Tensor]:
        """The student's tensors unprefixed (what the agent loads), the training-only modules' under their names."""
        return {
            ("" if name == "student" else f"{name}.") + k: v
            for name, m in self.modules().items()
            for k, v in m.state_dict().items()
        }

    def load_state(self, state: dict[str, torch.Tensor]) -> None:
        extra = {name for name in self.modules() if name != "student"}
        for name, module in self.modules().items():
            if name == "student":
                own = {k: v for k, v in state.items() if k.split(".")[0] not in extra}
            else:
                own = {k.removeprefix(f"{name}."): v for k, v in state.items() if k.startswith(f"{name}.")}
            module.load_state_dict(own)

    def losses(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """The total loss of one batch and every term's value (unweighted), for the log."""
        recipe, d = self.recipe, self.recipe.distill
        perception = self.student.perceive(batch["bev"])
        targets = target_boxes(batch["agents"])
        visible = agents_in_raster(batch["agents"], batch["agent_mask"], recipe.bev.bev_config())
        matches = match(perception["objectness"], perception["boxes"], targets, visible, d.hungarian)
        future, future_valid = matched_futures(matches, batch, recipe.model.agent_queries)
        plan_targets = {"expert_plan": batch["expert_plan"], "agent_future": future, "agent_future_valid": future_valid}
        out = self.student.plan(perception, batch["status"], plan_targets)
        loss, best, terms = imitation_loss(out, batch, self.student.planner.anchors, recipe.loss)
        detection, motion = perception_loss(out, batch, matches, targets)
        loss = loss + d.detection_weight * detection + d.motion_weight * motion
        terms |= {"detection": detection.item(), "motion": motion.item()}
        if "generative_kl" in out:
            loss = loss + d.generative_weight * out["generative_kl"]
            terms["generative_kl"] = out["generative_kl"].item()
        if self.qnets is not None:
            rl, rl_terms = self.qnets.loss(out, batch, recipe.loss, best)
            loss = loss + recipe.loss.rl_weight * rl
            terms |= rl_terms
        if d.uses_teacher:
            kd = {
                "kd_instance": (
                    d.instance_weight,
                    instance_distillation(out["agent_features"], batch["teacher_agent_tokens"], matches),
                ),
                "kd_classification": (
                    d.classification_weight,
                    classification_distillation(out["logits"], batch["teacher_logits"], batch["command"]),
                ),
            }
            if self.adapter is not None:
                kd["kd_decoder"] = (
                    d.decoder_weight,
                    decoder_distillation(out["decoder_features"], batch["teacher_decoder_features"], self.adapter),
                )
            loss = loss + d.kd_weight * sum(weight * value for weight, value in kd.values())
            terms |= {name: value.item() for name, (_, value) in kd.items()}
        terms["total"] = loss.item()
        return loss, terms

    def train_round(self, frames: StudentFrames, paths: list[Path], spec: CollectionRound, generator, progress) -> dict:
        """spec.epochs over the frames of paths (one-cycle learning rate); the mean of every term."""
        data = frames.select(paths)
        n = len(data["command"])
        params = self.parameters()
        optimizer = torch.optim.AdamW(params, lr=spec.lr, weight_decay=1e-4)
        steps = spec.epochs * -(-n // self.recipe.batch_size)
        scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, spec.lr, total_steps=steps)
        for module in self.modules().values():
            module.train()
        sums: dict[str, float] = {}
        task = progress.add_task("  training", total=steps, status="")
        for _ in range(spec.epochs):
            sums = {}
            for batch in frames.batches(data, self.recipe.batch_size, generator):
                loss, terms = self.losses(batch)
                step(loss, optimizer, scheduler, params)
                accumulate(sums, terms, len(batch["command"]))
                progress.update(task, advance=1, status=f"loss {terms['total']:.3f}")
        progress.remove_task(task)
        return {f"train_{k}": v / n for k, v in sums.items()} | {"train_frames": n}

    @torch.no_grad()
    def validate(self, frames: StudentFrames, paths: list[Path]) -> dict[str, float]:
        """Open-loop metrics of the chosen plans on the validation shards."""
        self.student.eval()
        data = frames.select(paths)
        plans = []
        for batch in frames.batches(data, 256, None):
            out = self.student(batch)
            chosen = select_modes(out["logits"], batch["command"])
            plans.append(out["trajectories"][torch.arange(len(chosen)), chosen])
        tensors = {
            key: torch.from_numpy(data[key]) for key in ("expert_plan", "status", "agent_future", "agent_future_valid")
        }
        return {f"val_{k}": v for k, v in open_loop_metrics(torch.cat(plans), tensors).items()}


def train_student(config_path: Path, out: Path | None = None) -> None:
    # -- recipe -------------------------------------------------------------------------------------
    config = read_recipe(config_path)  # recorded in the weights as resolved
    recipe = validate_config(StudentRecipe, config, str(config_path))
    run_dir = make_folder(Path(out or recipe.run_dir), "--out" if out else f"{config_path}: field 'run_dir'")
    make_folder(Path(recipe.output).parent, f"{config_path}: field 'output'")
    torch.set_num_threads(recipe.threads)
    bev = recipe.bev.bev_config()

    # -- the frozen teacher and its vocabulary ------------------------------------------------------
    try:
        teacher, teacher_meta = load_model(Path(recipe.teacher))
    except UserError as error:
        raise UserError(f"{config_path}: field 'teacher': {error}") from None
    if teacher_meta.get("kind") != "teacher" or teacher_meta["model"] != asdict(recipe.model.planner):
        raise UserError(
            f"{config_path}: field 'teacher': not a teacher with the 'model.planner' section's architecture"
        )
    trainer = Trainer(recipe, teacher.planner.anchors)
    frames = StudentFrames(teacher if recipe.distill.uses_teacher else None)
    metadata = {  # every file adds "model": the student's config as of that round (the ego memory may switch)
        "kind": "student",
        "bev": asdict(bev),
        "config": config,
        "teacher": recipe.teacher,
    }

    # -- rounds -------------------------------------------------------------------------------------
    log_path, rows = run_dir / "log.csv", []
    if log_path.exists():
        with open(log_path) as handle:
            rows = list(csv.DictReader(handle))
    train_paths: list[Path] = []
    val_paths: list[Path] = []
    if recipe.data_from is not None:
        for data_dir in collected_rounds(Path(recipe.data_from), f"{config_path}: field 'data_from'"):
            own_train, own_val = split_round(data_dir, recipe)
            train_paths += own_train
            val_paths += own_val
    with _progress() as progress:
        rounds = progress.add_task("rounds", total=len(recipe.rounds), status="")
        for index, spec in enumerate(recipe.rounds):
            data_dir = run_dir / f"round{index}"
            checkpoint = run_dir / f"round{index}.safetensors"
            started = time.perf_counter()
            if spec.ego_memory is not None:
                trainer.use_ego_memory(spec.ego_memory)
            round_meta = metadata | {"model": asdict(trainer.student.cfg), "round": index}
            if spec.driver != "none":
                driver = None if spec.driver == "expert" else "student"
                learner = str(run_dir / f"round{index - 1}.safetensors")
                environment = {STUDENT_WEIGHTS_VARIABLE: learner} if driver else {}
                if not checkpoint.exists() or not (data_dir / "manifest.json").exists():
                    collect_with_progress(
                        recipe.scenarios,
                        spec.episodes,
                        spec.first_seed,
                        data_dir,
                        progress,
                        expert=recipe.expert,
                        driver=driver,
                        noise_fraction=spec.noise_fraction,
                        workers=recipe.workers,
                        bev_config=bev,
                        environment=environment,
                    )
                own_train, own_val = split_round(data_dir, recipe)
                train_paths += own_train
                val_paths += own_val
            collected_s = time.perf_counter() - started
            if checkpoint.exists():  # trained before an interruption
                trainer.load_state(load_weights(checkpoint)[0])
                progress.update(rounds, advance=1, status=f"round {index}: resumed from {checkpoint.name}")
                continue
            frames.add(train_paths + val_paths)  # a resumed run loads the earlier rounds' shards here
            generator = seed_everything(recipe.seed * 1000 + index)
            row = {"round": index, "driver": spec.driver, "collect_s": collected_s}
            row |= trainer.train_round(frames, train_paths, spec, generator, progress)
            row |= trainer.validate(frames, val_paths)
            row["round_s"] = time.perf_counter() - started
            save_state(trainer.state(), checkpoint, round_meta)
            rows.append(row)
            write_log(log_path, rows)
            progress.update(rounds, advance=1, status=f"round {index}: val L2@3s {row['val_l2_3s']:.2f} m")
            progress.console.print(
                f"round {index} ({spec.driver} drives): collected in {collected_s:.0f} s, trained on "
                f"{row['train_frames']} frames, {row['round_s']:.0f} s in all; val L2@3s {row['val_l2_3s']:.2f} m"
            )
    total_s = sum(float(row["round_s"]) for row in rows)
    # The shipped file: the student and the Q networks (a later fine-tune continues them); the adapter is
    # used only in training and left out.
    state = {k: v for k, v in trainer.state().items() if not k.startswith("adapter.")}
    summary = {"train_frames": float(rows[-1]["train_frames"]), "schedule_s": total_s}  # the last round's
    save_state(state, Path(recipe.output), metadata | {"model": asdict(trainer.student.cfg)} | summary)
    print(f"wrote {recipe.output}: {len(recipe.rounds)} rounds in {total_s / 60:.1f} min; log {log_path}")


def collected_rounds(run_dir: Path, source: str) -> list[Path]:
    """The round folders of a run that collected data (round0, round1, ... in order; rounds that only trained
    have none)."""
    rounds = [d.parent for d in run_dir.glob("round*/manifest.json")]
    if not rounds:
        raise UserError(
            f"{source}: no collected rounds in {run_dir} (round*/manifest.json): train the run that collects them "
            "first, e.g. `simbench train student -c configs/student.yaml`"
        )
    return sorted(rounds, key=lambda d: int(d.name.removeprefix("round")))


def split_round(data_dir: Path, recipe: StudentRecipe) -> tuple[list[Path], list[Path]]:
    """The round's train and validation shards (per scenario, the highest seeds validate)."""
    names = [load_scenario(scenario).name for scenario in recipe.scenarios]  # a scenario may be a file
    return split(shard_paths(data_dir, names), recipe.validation_share)


def write_log(path: Path, rows: list[dict]) -> None:
    fields = sorted({key for row in rows for key in row}, key=lambda k: (k not in ("round", "driver"), k))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
