"""Training of the teacher and the ego-MLP baseline (`simbench train teacher|ego-mlp -c configs/...`).

Read top to bottom: config -> data -> vocabulary -> model -> loop (train, validate, log, checkpoint).
"""

from __future__ import annotations

import csv
import json
import random
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from safetensors.torch import save_file
from torch.utils.data import DataLoader

from agents.distilldrive.agent import load_model
from agents.distilldrive.data import FrameDataset, oversample, split_roots
from agents.distilldrive.losses import LossConfig, StatusQNetworks, imitation_loss, plan_brakes, plan_launches
from agents.distilldrive.model import STATUS_SCALE, EgoMLP, Teacher, TeacherConfig
from agents.distilldrive.recipes import EgoMLPRecipe, TeacherRecipe, TrainingRecipe
from agents.distilldrive.vocab import build_vocabulary, command_modes
from simbench.collect import collect
from simbench.errors import UserError, make_folder
from simbench.geometry import box_corners, boxes_overlap
from simbench.observe.structured import STATUS_SPEED
from simbench.recipe import read_recipe, validate_config


def _output_folders(recipe: TrainingRecipe, source: str | Path, out: Path | None, default_run_dir: str) -> Path:
    """Create the run folder (log, checkpoints) and the output weights' folder before any work, so that a
    path that cannot be written fails at once rather than after training; returns the run folder. source names
    the recipe in errors."""
    run_dir = make_folder(
        Path(out or recipe.run_dir or default_run_dir), "--out" if out else f"{source}: field 'run_dir'"
    )
    make_folder(Path(recipe.output).parent, f"{source}: field 'output'")
    return run_dir


def seed_everything(seed: int) -> torch.Generator:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    return torch.Generator().manual_seed(seed)


def select_modes(logits: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
    """The highest-scoring mode among the six of each sample's command."""
    mask = torch.full_like(logits, -torch.inf)
    for c in range(3):
        rows = command == c
        mask[rows, command_modes(c)] = 0.0
    return (logits + mask).argmax(-1)


def open_loop_metrics(plan: torch.Tensor, batch: dict[str, torch.Tensor]) -> dict[str, float]:
    """L2 (m) at 1 / 2 / 3 s of the chosen plan against the expert's, and its collision rate against the
    agents' recorded future boxes (the paper's nuScenes metrics); also the share of the expert's braking
    frames in which the plan brakes too (`brake_recall`) and of its launches from standing in which the
    plan drives off too (`launch_recall`); NaN without any."""
    error = (plan[..., :2] - batch["expert_plan"][..., :2]).norm(dim=-1)
    metrics = {f"l2_{t}s": error[:, 2 * t - 1].mean().item() for t in (1, 2, 3)}
    speed = batch["status"][:, STATUS_SPEED]
    expert_brakes = plan_brakes(batch["expert_plan"], speed)
    metrics["brake_recall"] = plan_brakes(plan, speed)[expert_brakes].float().mean().item()
    expert_launches = plan_launches(batch["expert_plan"], speed)
    metrics["launch_recall"] = plan_launches(plan, speed)[expert_launches].float().mean().item()
    p = plan.numpy()
    future, valid = batch["agent_future"].numpy(), batch["agent_future_valid"].numpy()
    ego = box_corners(p[..., 0], p[..., 1], p[..., 2], 5.0, 2.0)  # [B, 8, 4, 2]
    others = box_corners(future[..., 0], future[..., 1], future[..., 2], future[..., 3], future[..., 4])
    hit = boxes_overlap(ego[:, None], others) & valid  # [B, N, 8]
    metrics["collision_rate"] = float(hit.any(axis=(1, 2)).mean())
    return metrics


def _loader(dataset: FrameDataset, batch_size: int, shuffle: bool, generator: torch.Generator) -> DataLoader:
    return DataLoader(dataset, batch_size=batch_size, shuffle=shuffle, generator=generator, num_workers=0)


def _progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[status]}"),
    )


def collect_with_progress(
    scenarios: list[str],
    episodes: int,
    first_seed: int,
    data_dir: Path,
    progress: Progress,
    **options: Any,
) -> dict[str, Any]:
    """simbench.collect.collect (options: expert, driver, noise_fraction, workers, bev_config, environment) with
    a progress bar; existing shards are kept, so an interrupted collection resumes."""
    task = progress.add_task(
        f"  collecting ({options.get('driver') or options.get('expert')} drives)",
        total=len(scenarios) * episodes,
        status="",
    )
    manifest = collect(
        scenarios, episodes, first_seed, data_dir, progress=lambda: progress.update(task, advance=1), **options
    )
    progress.remove_task(task)
    return manifest


def save_weights(module: torch.nn.Module, path: Path, metadata: dict[str, Any]) -> None:
    """safetensors: tensors and a JSON metadata string; loading it executes no code."""
    save_state(module.state_dict(), path, metadata)


def save_state(state: dict[str, torch.Tensor], path: Path, metadata: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    save_file({k: v.contiguous() for k, v in state.items()}, str(tmp), metadata={"simbench": json.dumps(metadata)})
    tmp.replace(path)  # a run killed while writing leaves the previous file, never half of one


def train_teacher(config_path: Path, out: Path | None = None) -> None:
    """One training run (configs/teacher-focal.yaml, say), or a whole DAgger schedule (configs/teacher.yaml)."""
    config = read_recipe(config_path)  # recorded in the weights as resolved
    from agents.distilldrive.teacher_schedule import is_schedule, train_schedule  # it builds on this module

    if is_schedule(config):
        train_schedule(config, config_path, out)
        return
    recipe = validate_config(TeacherRecipe, config, str(config_path))
    fit_teacher(recipe, config, _output_folders(recipe, config_path, out, "runs/teacher"), str(config_path))


def fit_teacher(recipe: TeacherRecipe, config: dict, run_dir: Path, source: str) -> None:
    """Train the teacher of a validated recipe (config: the recipe as read, recorded in the weights) into
    run_dir (log, checkpoints) and recipe.output; source names the recipe in errors."""
    # -- config -----------------------------------------------------------------------------------
    model_cfg, loss_cfg, vocabulary = recipe.model, recipe.loss, recipe.vocabulary_kind
    generator = seed_everything(recipe.seed)
    torch.set_num_threads(recipe.threads)

    # -- data and vocabulary ----------------------------------------------------------------------
    train_paths, val_paths = split_roots(recipe.data, recipe.validation_share, recipe.scenarios)
    train_paths = oversample(train_paths, recipe.oversample, source)
    train_set = FrameDataset(train_paths, recovery_data=recipe.recovery_data)
    val_set = FrameDataset(val_paths)
    print(f"train {len(train_set)} frames ({len(train_paths)} episodes), val {len(val_set)} frames")

    # -- model and optimiser ----------------------------------------------------------------------
    if vocabulary != "init":
        anchors = torch.from_numpy(
            build_vocabulary(
                train_set.tensors["expert_plan"].numpy(),
                train_set.tensors["command"].numpy(),
                recipe.seed,
                vocabulary,
            )
        )
    if recipe.init:  # fine-tune an earlier round: its weights and (by default) its vocabulary
        model = _warm_start(Path(recipe.init), model_cfg, source)
        if vocabulary != "init":
            model.planner.anchors.copy_(anchors)
    else:
        model = Teacher(model_cfg, anchors)
    qnets = StatusQNetworks() if loss_cfg.rl_weight > 0 else None
    params = list(model.parameters()) + (list(qnets.parameters()) if qnets else [])
    optimizer = torch.optim.AdamW(params, lr=recipe.lr, weight_decay=1e-4)
    steps = recipe.epochs * (len(train_set) // recipe.batch_size + 1)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, recipe.lr, total_steps=steps)
    metadata = {
        "kind": "teacher",
        "model": asdict(model_cfg),
        "config": config,
        "train_frames": len(train_set),
        "val_frames": len(val_set),
    }

    # -- loop -------------------------------------------------------------------------------------
    log_path = run_dir / "log.csv"
    best_l2, started, rows = np.inf, time.perf_counter(), []
    with _progress() as progress:
        task = progress.add_task("teacher", total=recipe.epochs, status="")
        for epoch in range(recipe.epochs):
            model.train()
            sums: dict[str, float] = {}
            for batch in _loader(train_set, recipe.batch_size, True, generator):
                batch["ego_history"] = drop_past_motion(batch["ego_history"], recipe.history_dropout, generator)
                out = model(batch)
                loss, best, terms = imitation_loss(out, batch, model.planner.anchors, loss_cfg)
                if qnets is not None:
                    rl, rl_terms = qnets.loss(out, batch, loss_cfg, best)
                    loss = loss + loss_cfg.rl_weight * rl
                    terms |= rl_terms
                step(loss, optimizer, scheduler, params)
                accumulate(sums, terms, len(batch["command"]))
            row = {"epoch": epoch, **{f"train_{k}": v / len(train_set) for k, v in sums.items()}}
            row |= {f"val_{k}": v for k, v in evaluate_teacher(model, val_set, loss_cfg).items()}
            row["elapsed_s"] = time.perf_counter() - started
            rows.append(row)
            with open(log_path, "w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=list(row))
                writer.writeheader()
                writer.writerows(rows)
            save_weights(model, run_dir / "last.safetensors", metadata | {"epoch": epoch})
            if row["val_l2_3s"] < best_l2:
                best_l2 = row["val_l2_3s"]
                save_weights(model, run_dir / "best.safetensors", metadata | {"epoch": epoch})
            progress.update(
                task, advance=1, status=f"val L2@3s {row['val_l2_3s']:.2f} m, col {row['val_collision_rate']:.3f}"
            )
    output = Path(recipe.output)
    save_weights(model, output, metadata | {"epoch": recipe.epochs - 1, "train_time_s": time.perf_counter() - started})
    print(f"wrote {output} after {time.perf_counter() - started:.0f} s; log {log_path}")


def step(loss: torch.Tensor, optimizer, scheduler, params: list[torch.nn.Parameter]) -> None:
    """One optimiser step with the gradient norm clipped at 5 and the learning-rate schedule advanced."""
    optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(params, 5.0)
    optimizer.step()
    scheduler.step()


def accumulate(sums: dict[str, float], terms: dict[str, float], frames: int) -> None:
    """Add one batch's loss terms, weighted by its frames, to the epoch's sums (for per-frame means)."""
    for key, value in terms.items():
        sums[key] = sums.get(key, 0.0) + value * frames


def drop_past_motion(history: torch.Tensor, share: float, generator: torch.Generator) -> torch.Tensor:
    """ChauffeurNet's past-motion dropout: in `share` of the frames only the current ego frame is left (the
    past ones are zeroed, valid flag included, so the decoder treats them as padding). A planner that sees
    its own past can copy it, standing on because it stood, instead of reading the scene."""
    if share == 0:  # draws nothing, so the recipes without it shuffle as before
        return history
    hidden = torch.rand(history.shape[0], generator=generator) < share
    history = history.clone()
    history[hidden, :-1] = 0.0
    return history


def _warm_start(path: Path, model_cfg: TeacherConfig, source: str) -> Teacher:
    """The teacher saved at path, checked to have the config's architecture."""
    try:
        model, metadata = load_model(path)
    except UserError as error:  # missing, corrupt or not safetensors: say which config field named it
        raise UserError(f"{source}: field 'init': {error}") from None
    if metadata.get("kind") != "teacher" or metadata.get("model") != asdict(model_cfg):
        raise UserError(f"{source}: field 'init': {path} is not a teacher with this config's 'model' section")
    return model


@torch.no_grad()
def evaluate_teacher(model: Teacher, dataset: FrameDataset, loss_cfg: LossConfig) -> dict[str, float]:
    model.eval()
    totals: dict[str, float] = {}
    plans = []
    for batch in _loader(dataset, 256, False, torch.Generator()):
        out = model(batch)
        _, _, terms = imitation_loss(out, batch, model.planner.anchors, loss_cfg)
        chosen = select_modes(out["logits"], batch["command"])
        plans.append(out["trajectories"][torch.arange(len(chosen)), chosen])
        predicted_speed = out["status"][:, STATUS_SPEED] * STATUS_SCALE[STATUS_SPEED]
        terms["status_l1_speed"] = (predicted_speed - batch["status"][:, STATUS_SPEED]).abs().mean().item()
        for key, value in terms.items():
            totals[key] = totals.get(key, 0.0) + value * len(batch["command"])
    means = {key: value / len(dataset) for key, value in totals.items()}
    return means | open_loop_metrics(torch.cat(plans), dataset.tensors)


def train_ego_mlp(config_path: Path, out: Path | None = None) -> None:
    config = read_recipe(config_path)  # recorded in the weights as resolved
    recipe = validate_config(EgoMLPRecipe, config, str(config_path))
    run_dir = _output_folders(recipe, config_path, out, "runs/ego-mlp")
    generator = seed_everything(recipe.seed)
    train_paths, val_paths = split_roots(recipe.data, recipe.validation_share, recipe.scenarios)
    train_set, val_set = FrameDataset(train_paths), FrameDataset(val_paths)
    model = EgoMLP(recipe.hidden)
    optimizer = torch.optim.AdamW(model.parameters(), lr=recipe.lr, weight_decay=1e-4)
    started, rows = time.perf_counter(), []
    with _progress() as progress:
        task = progress.add_task("ego-mlp", total=recipe.epochs, status="")
        for epoch in range(recipe.epochs):
            model.train()
            for batch in _loader(train_set, recipe.batch_size, True, generator):
                loss = torch.nn.functional.l1_loss(
                    model(batch["status"] / STATUS_SCALE, batch["command"]), batch["expert_plan"]
                )
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            model.eval()
            with torch.no_grad():
                batch = val_set.tensors
                plan = model(batch["status"] / STATUS_SCALE, batch["command"])
                row = {"epoch": epoch, **{f"val_{k}": v for k, v in open_loop_metrics(plan, batch).items()}}
            rows.append(row)
            progress.update(task, advance=1, status=f"val L2@3s {row['val_l2_3s']:.2f} m")
    with open(run_dir / "log.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    output = Path(recipe.output)
    save_weights(
        model,
        output,
        {
            "kind": "ego-mlp",
            "hidden": recipe.hidden,
            "config": config,
            "train_frames": len(train_set),
            "train_time_s": time.perf_counter() - started,
        },
    )
    print(f"wrote {output} after {time.perf_counter() - started:.0f} s")
