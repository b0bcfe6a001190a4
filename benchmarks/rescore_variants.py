"""The selection variants of the README's rescore table, as one agent configured from the environment.

Run a variant on the validation seeds, e.g. the open-ends, imminent-contact and brake row:

    RESCORE_OPEN_ENDS=1 RESCORE_IMMINENT_S=2 RESCORE_BRAKE=5 RESCORE_LANE_S=1 PYTHONPATH=benchmarks \\
      simbench run --agent rescore_variants:RescoreVariant -s highway ... --episodes 20 --seed 2000 --workers 2

RESCORE_LANE_S (s, default 4): the lane check's horizon. RESCORE_CONTACT_S (s, default 3): the contact
check's cap. RESCORE_OPEN_ENDS=1: lanes that leave the observation extend past their end.
RESCORE_IMMINENT_S (s, default 0 = always rescore): keep the model's choice unless it leaves the lanes
within the lane horizon or touches a forecast within this time. RESCORE_BRAKE (m/s^2, default 0 = none):
add a candidate that brakes at this rate along the model's choice. RESCORE_SLOWER=1: candidates may
not travel farther than the model's choice (the rescore may only slow down). With every default, it
is `teacher-rescore`.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from agents.distilldrive.agent import TeacherAgent
from agents.distilldrive.rescore import CHECK_DT, densify, ego_boxes, first_contact, first_off_road
from agents.distilldrive.vocab import command_modes
from simbench.agent import AgentInput
from simbench.control import PLAN_DT, PLAN_STEPS
from simbench.errors import UserError
from simbench.geometry import interpolate_polyline, polyline_arclength
from simbench.observe.structured import STATUS_SPEED

if TYPE_CHECKING:
    import torch


def _env(name: str, default: float) -> float:
    return float(os.environ.get(f"RESCORE_{name}", default))


def brake_along(mode: np.ndarray, speed: float, decel: float) -> np.ndarray:
    """Plan poses [8, 3] on the path of mode [8, 3], braking from speed at decel (m/s^2) to a stop."""
    path = np.concatenate([np.zeros((1, 2)), mode[:, :2]])
    length = polyline_arclength(path)[-1]
    if length < 0.1:
        return np.zeros((PLAN_STEPS, 3))
    t = np.arange(1, PLAN_STEPS + 1) * PLAN_DT
    travelled = np.where(t < speed / decel, speed * t - 0.5 * decel * t**2, 0.5 * speed**2 / decel)
    xy, heading = interpolate_polyline(path, np.minimum(travelled, length))
    return np.concatenate([xy, heading[:, None]], axis=1)


class RescoreVariant(TeacherAgent):
    """The shipped teacher with the rescore variant the RESCORE_* variables describe."""

    name = "rescore-variant"

    def __init__(self) -> None:
        super().__init__()
        horizon = PLAN_STEPS * PLAN_DT
        lane_s = _env("LANE_S", horizon)
        if not 0 < lane_s <= horizon:  # longer would never pass the imminent test: plans end at 4 s
            raise UserError(f"RESCORE_LANE_S={lane_s:g}: must be in (0, {horizon:g}] s, the plans' horizon")
        self.lane_steps = round(lane_s / CHECK_DT)
        self.contact_steps = round(_env("CONTACT_S", 3.0) / CHECK_DT)
        self.imminent_steps = round(_env("IMMINENT_S", 0.0) / CHECK_DT)
        self.brake = _env("BRAKE", 0.0)
        self.open_ends = _env("OPEN_ENDS", 0) == 1
        self.slower = _env("SLOWER", 0) == 1

    def choose(self, modes: np.ndarray, logits: torch.Tensor, observation: AgentInput) -> np.ndarray:
        logits = logits.numpy().astype(float)
        candidates = np.arange(len(logits))[command_modes(int(observation.command))]
        options, option_logits = modes[candidates], logits[candidates]
        choice = int(np.argmax(option_logits))  # stays the argmax through the filters below
        if self.slower:
            travelled = np.linalg.norm(options[..., :2], axis=-1).max(axis=1)
            keep = travelled <= travelled[choice] + 0.5
            options, option_logits, choice = options[keep], option_logits[keep], int(np.argmax(option_logits[keep]))
        if self.brake > 0:
            brake = brake_along(options[choice], float(observation.status[STATUS_SPEED]), self.brake)
            options, option_logits = np.concatenate([options, brake[None]]), np.append(option_logits, -np.inf)
        ego = ego_boxes(densify(options))
        off_road = first_off_road(ego[:, : self.lane_steps], observation.structured, self.open_ends)
        contact = np.minimum(first_contact(ego, observation.structured), self.contact_steps)
        if contact[choice] >= self.imminent_steps > 0 and off_road[choice] >= self.lane_steps:
            return options[choice]
        return options[np.lexsort((option_logits, contact, off_road))[-1]]
