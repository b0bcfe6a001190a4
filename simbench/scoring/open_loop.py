"""Open-loop scores: every plan an agent makes while moved along a logged episode, scored as NAVSIM scores one.

In an open-loop episode the ego stands, at every replanning step, where the log's ego (the reference planner)
stood, and sees what it saw. Each of the agent's 4 s plans is then

- driven by the harness's tracker and bicycle model from that logged state for the log's next 4 s (what is
  left of it near the end), against the logged agents and signals, and that rollout is scored with the
  closed-loop terms: NC, DAC, TTC, comfort, TLC, lane keeping; EP is its progress over that of the expert's
  logged plan at the same step, driven the same way (NAVSIM's PDMS of one plan, whose EP divides by the
  best PDM-Closed proposal);
- compared with that expert plan at 1, 2 and 3 s (L2), and its eight poses are checked against the agents'
  logged boxes at those times (the open-loop columns of nuScenes-style papers; the teacher's training
  metric in agents/distilldrive/train.py).

Each plan also gets NAVSIM v2's two-frame extended comfort against the plan made one replanning step before
it, both rollouts compared over the time they share (simbench.scoring.extended.two_frame_extended_comfort):
1 or 0, none for the first plan, whose EPDMS then leaves EC and its weight out, as NAVSIM's does.

The episode's score is the mean over its plans (a collision or off-road flag: whether any plan has one); its
EC is the mean over the plans that have one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from simbench.control import PLAN_DT, PLAN_STEPS, Plan, Tracker, bicycle_step
from simbench.geometry import box_corners, boxes_overlap, to_world
from simbench.scoring import extended
from simbench.scoring.pdms import EpisodeScore, extended_pdms, progress_along_route, score_trace
from simbench.trace import EGO_FIELDS, Trace
from simbench.world import EgoState

L2_HORIZONS_S = (1, 2, 3)
MEAN_FIELDS = (
    "nc",
    "dac",
    "ttc",
    "comfort",
    "ep",
    "tlc",
    "pdms",
    "ec",
    "lane_keeping",
    "epdms",
    "comfortable_fraction",
    "progress_m",
    "reference_progress_m",
    "mean_speed",
    "l2_1s",
    "l2_2s",
    "l2_3s",
    "plan_collision",
)
ANY_FIELDS = ("any_collision", "at_fault_collision", "off_road")
PLAN_SCORE_FIELDS = ("pdms", "epdms", "ec", "ep", "l2_1s", "l2_2s", "l2_3s", "plan_collision")  # kept per plan


def rollout(log: Trace, step: int, poses: np.ndarray, steps: int) -> np.ndarray:
    """[steps + 1, 9] EGO_FIELDS: the plan (ego frame at `step`) driven from the logged ego state at `step`."""
    state = EgoState(**{name: float(value) for name, value in zip(EGO_FIELDS, log.ego[step])})
    tracker = Tracker(log.dt, accel=state.accel)
    tracker.set_plan(Plan(np.asarray(poses, float)), state, float(log.t[step]))
    states = [state]
    for k in range(step, step + steps):
        states.append(bicycle_step(states[-1], tracker.control(states[-1], float(log.t[k])), log.dt))
    return np.array([[getattr(s, name) for name in EGO_FIELDS] for s in states])


def hits_logged_boxes(log: Trace, step: int, poses: np.ndarray) -> bool:
    """Whether the ego's box at any of the plan's poses overlaps an agent's logged box at that time."""
    x, y, heading, length, width = log.ego_box(step)
    later = step + int(round(PLAN_DT / log.dt)) * np.arange(1, PLAN_STEPS + 1)
    known = later < len(log)
    later, poses = later[known], np.asarray(poses, float)[known]
    xy = to_world(poses[:, :2], np.array([x, y]), heading)
    ego = box_corners(xy[:, 0], xy[:, 1], heading + poses[:, 2], length, width)  # [P, 4, 2]
    others = box_corners(*log.agent_box(later))  # [P, N, 4, 2]
    return bool((log.agent_valid[later] & boxes_overlap(ego[:, None], others)).any())


def horizon(log: Trace, step: int) -> int:
    """How many steps a plan made at `step` is driven: its 4 s, or what is left of the log."""
    return min(int(round(PLAN_STEPS * PLAN_DT / log.dt)), len(log) - 1 - step)


def score_plan(
    log: Trace, step: int, poses: np.ndarray, expert_poses: np.ndarray, states: np.ndarray | None = None
) -> EpisodeScore:
    """One plan made at `step` of the log, scored against the log and the expert's plan of that step;
    `states`: its rollout, if already driven."""
    steps = horizon(log, step)
    scene = log.window(step, step + steps + 1)
    expert = dataclasses.replace(scene, ego=rollout(log, step, expert_poses, steps))
    planned = dataclasses.replace(scene, ego=rollout(log, step, poses, steps) if states is None else states)
    score = score_trace(planned, progress_along_route(expert))
    if score.ttc_violation_s is not None:  # from the episode's start, as in closed loop
        score.ttc_violation_s += float(log.t[step] - log.t[0])
    error = np.linalg.norm(np.asarray(poses, float)[:, :2] - np.asarray(expert_poses, float)[:, :2], axis=-1)
    score.l2_1s, score.l2_2s, score.l2_3s = (float(error[int(round(h / PLAN_DT)) - 1]) for h in L2_HORIZONS_S)
    score.plan_collision = float(hits_logged_boxes(log, step, poses))
    return score


def _mean(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def expert_plans(trace: Trace, log: Trace) -> np.ndarray:
    """[K, 8, 3]: the log's own plan at the step of each of the open-loop episode's plans (ego frame)."""
    expert = dict(zip(log.plan_steps.tolist(), log.plan_poses))
    steps = trace.plan_steps.tolist()
    if not steps or any(step not in expert for step in steps):
        raise ValueError("the open-loop episode's plans are not at the log's planning steps")
    return np.stack([expert[step] for step in steps])


def score_plans(trace: Trace, log: Trace) -> list[EpisodeScore]:
    """Every plan of an open-loop episode scored on its own, with its two-frame EC against the plan before."""
    steps = trace.plan_steps.tolist()
    rollouts = [rollout(log, step, poses, horizon(log, step)) for step, poses in zip(steps, trace.plan_poses)]
    plans = [
        score_plan(log, step, poses, expert, states)
        for step, poses, expert, states in zip(steps, trace.plan_poses, expert_plans(trace, log), rollouts)
    ]
    for k, plan in enumerate(plans):  # replaces score_trace's EC, which compares a rollout's own plans: none
        plan.ec = None
        if k:
            plan.ec = extended.two_frame_extended_comfort(rollouts[k - 1], rollouts[k], steps[k] - steps[k - 1], log.dt)
        plan.epdms = extended_pdms(plan)
    return plans


def plan_score_table(plans: list[EpisodeScore]) -> dict[str, list[float | None]]:
    """The PLAN_SCORE_FIELDS of every plan, one list per field (what a saved open-loop trace keeps)."""
    return {name: [getattr(plan, name) for plan in plans] for name in PLAN_SCORE_FIELDS}


def score_open_loop(trace: Trace, log: Trace, plans: list[EpisodeScore] | None = None) -> EpisodeScore:
    """Score an open-loop episode (`trace`: the log's Worlds with the agent's plans) against the log it moved
    along (with the expert's plans): the means of ``plans`` (:func:`score_plans`, computed if not given).
    A failed episode scores 0 with its reason, as in closed loop."""
    if trace.meta.get("failure"):
        return score_trace(trace, None)
    plans = score_plans(trace, log) if plans is None else plans
    score = EpisodeScore(
        **{name: _mean([getattr(p, name) for p in plans]) for name in MEAN_FIELDS},
        **{name: any(getattr(p, name) for p in plans) for name in ANY_FIELDS},
    )
    score.collision_types = sorted({kind for p in plans for kind in p.collision_types})
    score.ttc_violation_s = min((p.ttc_violation_s for p in plans if p.ttc_violation_s is not None), default=None)
    score.duration_s = float(trace.t[-1] - trace.t[0])
    score.latency_ms = float(trace.plan_latency_ms.mean())
    return score
