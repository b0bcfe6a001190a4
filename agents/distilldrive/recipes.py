"""The training recipes in configs/ (`simbench train teacher|ego-mlp -c ...`) as strict models.

Paths in a recipe (data, init, output, run_dir) are relative to the current folder, the checkout's root.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, NonNegativeInt, PositiveFloat, PositiveInt, model_validator

from agents.distilldrive.losses import LossConfig
from agents.distilldrive.model import TeacherConfig
from agents.distilldrive.vocab import VOCABULARIES
from simbench.recipe import Recipe

Share = Annotated[float, Field(ge=0, lt=1)]
Vocabulary = Literal[("init", *VOCABULARIES)]


class TrainingRecipe(Recipe):
    """What both trainers read: data, output, schedule."""

    data: str | list[str]  # dataset folders (`simbench collect --out`), each split on its own
    output: str  # the weights file written at the end
    run_dir: str | None = None  # log and checkpoints; default runs/<trainer>
    seed: NonNegativeInt
    epochs: PositiveInt
    batch_size: PositiveInt
    lr: PositiveFloat = 1e-3
    validation_share: Share = 0.1
    scenarios: list[str] | None = None  # only these scenarios' shards (default: all)


class TeacherRecipe(TrainingRecipe):
    model: TeacherConfig = TeacherConfig()
    loss: LossConfig = LossConfig()
    threads: PositiveInt = 2
    init: str | None = None  # fine-tune these weights (an earlier DAgger round)
    vocabulary: Vocabulary | None = None  # default: init with `init`, else kmeans
    history_dropout: Share = 0.0  # share of training frames that see only the current ego frame
    recovery_data: bool = True  # train on the episodes with control noise too
    oversample: dict[str, PositiveInt] = {}  # scenario -> times its training shards are repeated

    @model_validator(mode="after")
    def _vocabulary_needs_init(self) -> TeacherRecipe:
        if self.vocabulary == "init" and self.init is None:
            raise ValueError("vocabulary: 'init' needs an 'init' weights file to take it from")
        return self

    @property
    def vocabulary_kind(self) -> str:
        return self.vocabulary or ("init" if self.init else "kmeans")


class EgoMLPRecipe(TrainingRecipe):
    hidden: PositiveInt = 128
