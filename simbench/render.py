"""Episode animations (GIF / MP4) drawn from a saved Trace, without rerunning the simulator.

A colour top-down view around the ego, which looks up the image as in the student's BEV (but
larger): drivable area, lane centrelines, the route, other agents (vehicles, pedestrians, static
objects), signal stop lines, the ego, the plan in force (line with a dot per 0.5 s pose) and the
planner's other modes.  Mode opacity follows a weight per mode: the recorded scores themselves when
they all lie in [0, 1] (probabilities, or PDM-Closed's per-proposal PDMS), otherwise softmax(scores);
opacity grows with weight / max weight.  An overlay gives time, speed, the episode's score terms and
its termination reason; a collision (the ego box touching another box) is marked on its frames.

Every evaluation setting draws the same way: with replayed traffic the other agents are the log's; in
open loop the ego is the log's (the reference planner's) and the plan in force is the agent's, drawn
beside the expert's plan of that step, and the panel adds that plan's own scores.
"""

from __future__ import annotations

import importlib.util
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from simbench.errors import UserError, make_folder
from simbench.geometry import box_corners, boxes_overlap, to_local, to_world
from simbench.modes import CLOSED_LOOP, OPEN_LOOP, REPLAY, setting_of
from simbench.trace import EGO_XY, EgoField, Trace
from simbench.world import AgentKind, Signal

FORMATS = (".gif", ".mp4")
# Colours are RGB, the channel order imageio writes.
BACKGROUND = (34, 40, 34)
ROAD = (88, 88, 92)
CENTRELINE = (150, 150, 150)
ROUTE = (70, 130, 230)
VEHICLE = (90, 200, 255)
PEDESTRIAN = (240, 110, 240)
STATIC = (200, 150, 60)
EGO = (255, 255, 255)
PLAN = (255, 220, 0)
EXPERT_PLAN = (90, 230, 120)
MODE = (255, 150, 40)
COLLISION = (255, 40, 40)
SIGNAL_COLOURS = {Signal.GREEN: (40, 220, 60), Signal.YELLOW: (250, 210, 0), Signal.RED: (255, 40, 40)}
TEXT = (255, 255, 255)
FONT = cv2.FONT_HERSHEY_SIMPLEX
SETTING_NOTES = {(CLOSED_LOOP, REPLAY): ", replayed traffic", (OPEN_LOOP, REPLAY): ", open loop: the ego is the log's"}
SCORE_TERMS = (("NC", "nc"), ("DAC", "dac"), ("TTC", "ttc"), ("C", "comfort"), ("EP", "ep"), ("TLC", "tlc"))


@dataclass(frozen=True)
class RenderConfig:
    size: int = 512  # pixels, square
    resolution: float = 0.2  # metres per pixel: a 102 m wide view
    ego_row: float = 0.72  # the ego sits at this fraction of the height, so more road ahead is visible
    every: int = 2  # keep every n-th physics step: 10 Hz -> 5 frames/s


def mode_weights(scores: np.ndarray) -> np.ndarray:
    """Per-mode weights for shading: the scores if all lie in [0, 1], else their softmax (NaN = no mode)."""
    scores = np.asarray(scores, float)
    valid = np.isfinite(scores)
    weights = np.zeros_like(scores)
    if not valid.any():
        return weights
    s = scores[valid]
    if s.min() >= 0.0 and s.max() <= 1.0:
        weights[valid] = s
    else:
        e = np.exp(s - s.max())
        weights[valid] = e / e.sum()
    return weights


def episode_scores(trace: Trace) -> dict[str, Any]:
    """The episode's score record: stored by the runner in the trace, else recomputed post hoc (EP needs the
    reference planner's cached progress; without it EP and PDMS are unknown, shown as '-'). An open-loop
    trace's scores are those of its plans against the log: without the stored ones, all are unknown."""
    if "score" in trace.meta:
        return trace.meta["score"]
    if setting_of(trace.meta)[0] == OPEN_LOOP:
        return {}
    from simbench.runner import cached_reference_progress
    from simbench.scoring import score_trace

    reference = cached_reference_progress(trace.meta.get("scenario", ""), int(trace.meta.get("seed", -1)))
    score = score_trace(trace, reference).to_dict()
    if reference is None:
        score["ep"] = score["pdms"] = None
    return score


class FrameRenderer:
    """Draws frames of one Trace; pixel (u, v) = right, down; the ego faces up."""

    def __init__(self, trace: Trace, config: RenderConfig = RenderConfig()) -> None:
        self.trace, self.config = trace, config
        self.scores = episode_scores(trace)
        self._quads = self._lane_quads()
        self._stop_lines = self._signal_lines()
        ego_corners = box_corners(*trace.ego_box())
        agent_corners = box_corners(*trace.agent_box())
        self._touching = trace.agent_valid & boxes_overlap(ego_corners[:, None], agent_corners)  # [T, N]
        self._agent_corners = agent_corners
        self._view_radius = config.size * config.resolution  # generous: anything farther is off the image

    # -- geometry ------------------------------------------------------------------------------
    def _lane_quads(self) -> np.ndarray:
        lanes = self.trace.lanes
        normal = np.stack([-lanes.seg_dir[:, 1], lanes.seg_dir[:, 0]], -1) * 0.5 * lanes.widths[lanes.seg_lane, None]
        end = lanes.seg_start + lanes.seg_dir * lanes.seg_len[:, None]
        return np.stack([lanes.seg_start + normal, end + normal, end - normal, lanes.seg_start - normal], axis=1)

    def _signal_lines(self) -> list[tuple[int, np.ndarray]]:
        """(lane, [2, 2] world segment across the lane end) for every lane that ever has a signal."""
        lanes, lines = self.trace.lanes, []
        if not self.trace.signals.size:
            return lines
        for lane in np.nonzero((self.trace.signals != Signal.NONE).any(axis=0))[0]:
            line = lanes.centerlines[lane]
            direction = line[-1] - line[-2]
            direction = direction / max(np.linalg.norm(direction), 1e-6)
            normal = np.array([-direction[1], direction[0]]) * 0.5 * lanes.widths[lane]
            lines.append((int(lane), np.stack([line[-1] + normal, line[-1] - normal])))
        return lines

    def _pixels(self, world_xy: np.ndarray, step: int) -> np.ndarray:
        ego = self.trace.ego[step]
        local = to_local(np.asarray(world_xy, float).reshape(-1, 2), ego[EGO_XY], ego[EgoField.HEADING])
        cfg = self.config
        u = 0.5 * cfg.size - local[:, 1] / cfg.resolution
        v = cfg.ego_row * cfg.size - local[:, 0] / cfg.resolution
        return np.stack([u, v], -1).reshape(np.shape(world_xy))

    def _int(self, world_xy: np.ndarray, step: int) -> np.ndarray:
        return np.round(self._pixels(world_xy, step) * 16).astype(np.int32)  # 4 fractional bits (shift=4)

    # -- drawing -------------------------------------------------------------------------------
    def frame(self, step: int) -> np.ndarray:
        """RGB uint8 [size, size, 3] of physics step `step`."""
        trace, cfg = self.trace, self.config
        image = np.full((cfg.size, cfg.size, 3), BACKGROUND, np.uint8)
        cv2.fillPoly(image, list(self._int(self._quads, step)), ROAD, cv2.LINE_AA, shift=4)  # OpenCV clips
        lines = [self._int(line, step) for line in trace.lanes.centerlines]
        cv2.polylines(image, lines, False, CENTRELINE, 1, cv2.LINE_AA, shift=4)
        self._blend(image, lambda layer: self._route(layer, step), 0.35)
        for lane, segment in self._stop_lines:
            state = int(trace.signals[step, lane])
            if state in SIGNAL_COLOURS:
                cv2.polylines(image, [self._int(segment, step)], False, SIGNAL_COLOURS[state], 4, cv2.LINE_AA, shift=4)
        self._agents(image, step)
        self._plan(image, step)
        self._ego(image, step)
        self._overlay(image, step)
        return image

    def _route(self, layer: np.ndarray, step: int) -> None:
        width = max(1, int(round(2.5 / self.config.resolution)))
        cv2.polylines(layer, [self._int(self.trace.route.centerline, step)], False, ROUTE, width, cv2.LINE_AA, shift=4)

    @staticmethod
    def _blend(image: np.ndarray, draw, alpha: float) -> None:
        layer = image.copy()
        draw(layer)
        cv2.addWeighted(layer, alpha, image, 1.0 - alpha, 0.0, dst=image)

    def _agents(self, image: np.ndarray, step: int) -> None:
        trace = self.trace
        valid = trace.agent_valid[step]
        near = valid & (np.linalg.norm(trace.agent_xy[step] - trace.ego[step, EGO_XY], axis=-1) < self._view_radius)
        for n in np.nonzero(near)[0]:
            corners = self._int(self._agent_corners[step, n], step)
            kind = int(trace.agent_kind[step, n])
            colour = {AgentKind.STATIC: STATIC, AgentKind.PEDESTRIAN: PEDESTRIAN}.get(kind, VEHICLE)
            cv2.fillPoly(image, [corners], colour, cv2.LINE_AA, shift=4)
            if kind == AgentKind.STATIC:  # a cross: static objects read apart from stopped cars at a glance
                cv2.line(image, tuple(corners[0]), tuple(corners[2]), (60, 40, 10), 2, cv2.LINE_AA, shift=4)
                cv2.line(image, tuple(corners[1]), tuple(corners[3]), (60, 40, 10), 2, cv2.LINE_AA, shift=4)
            else:  # the front edge, so heading is visible
                cv2.line(image, tuple(corners[0]), tuple(corners[1]), (20, 20, 20), 2, cv2.LINE_AA, shift=4)
            if self._touching[step, n]:
                cv2.polylines(image, [corners], True, COLLISION, 3, cv2.LINE_AA, shift=4)

    def _ego(self, image: np.ndarray, step: int) -> None:
        corners = self._int(box_corners(*self.trace.ego_box(step)), step)
        cv2.fillPoly(image, [corners], EGO, cv2.LINE_AA, shift=4)
        cv2.line(image, tuple(corners[0]), tuple(corners[1]), (220, 30, 30), 3, cv2.LINE_AA, shift=4)
        if self._touching[step].any():
            cv2.polylines(image, [corners], True, COLLISION, 3, cv2.LINE_AA, shift=4)

    def _plan_in_force(self, step: int) -> int:
        """The index of the plan the ego follows at `step` (-1 before the first)."""
        return int(np.searchsorted(self.trace.plan_steps, step, side="right")) - 1

    def _plan(self, image: np.ndarray, step: int) -> None:
        trace = self.trace
        k = self._plan_in_force(step)
        if k < 0:
            return
        origin = trace.ego[trace.plan_steps[k]]

        def path(poses: np.ndarray) -> np.ndarray:  # ego frame at planning time -> pixels now
            points = np.concatenate([np.zeros((1, 2)), poses[:, :2]])
            return self._int(to_world(points, origin[EGO_XY], origin[EgoField.HEADING]), step)

        if trace.plan_modes is not None:
            weights = mode_weights(trace.plan_mode_scores[k])
            top = max(float(weights.max()), 1e-9)
            for m in np.argsort(weights):  # strongest last, on top
                modes = trace.plan_modes[k, m]
                if not np.isfinite(modes).all():
                    continue
                alpha = 0.1 + 0.6 * float(weights[m]) / top
                self._blend(
                    image, lambda layer, p=path(modes): cv2.polylines(layer, [p], False, MODE, 2, cv2.LINE_AA, 4), alpha
                )
        if trace.plan_expert_poses is not None:  # open loop: the logged expert's plan, wider, under the agent's
            cv2.polylines(image, [path(trace.plan_expert_poses[k])], False, EXPERT_PLAN, 6, cv2.LINE_AA, shift=4)
        chosen = path(trace.plan_poses[k])
        cv2.polylines(image, [chosen], False, PLAN, 2, cv2.LINE_AA, shift=4)
        for point in chosen[1:]:
            cv2.circle(image, tuple(point), 4 * 16, PLAN, -1, cv2.LINE_AA, shift=4)

    def _overlay(self, image: np.ndarray, step: int) -> None:
        trace, s, size = self.trace, self.scores, self.config.size
        meta = trace.meta
        setting = setting_of(meta)
        lines = [
            f"{meta.get('agent', '?')} on {meta.get('scenario', '?')}, seed {meta.get('seed', '?')}"
            + SETTING_NOTES.get(setting, ""),
            f"t {trace.t[step] - trace.t[0]:5.1f} s   speed {trace.ego[step, EgoField.SPEED]:5.1f} m/s",
            "   ".join(f"{label} {_fmt(s.get(key))}" for label, key in SCORE_TERMS) + f"   PDMS {_fmt(s.get('pdms'))}",
            f"({'means over the plans' if setting[0] == OPEN_LOOP else 'whole-episode scores'})   "
            f"end: {meta.get('termination') or '-'}" + (f" ({meta['failure']})" if meta.get("failure") else ""),
            *self._plan_scores(step),
        ]
        panel_h = 18 * len(lines) + 8
        self._blend(image, lambda layer: cv2.rectangle(layer, (0, 0), (size, panel_h), (0, 0, 0), -1), 0.6)
        for row, text in enumerate(lines):
            cv2.putText(image, text, (8, 18 + 18 * row), FONT, 0.48, TEXT, 1, cv2.LINE_AA)
        if self._touching[step].any():
            cv2.putText(image, "COLLISION", (size - 150, panel_h + 26), FONT, 0.8, COLLISION, 2, cv2.LINE_AA)
        self._legend(image)

    def _plan_scores(self, step: int) -> list[str]:
        """The panel's lines on the plan in force, from an open-loop trace's stored per-plan scores."""
        table, k = self.trace.meta.get("plan_scores"), self._plan_in_force(step)
        if not table or k < 0:
            return []
        plan = {name: values[k] for name, values in table.items()}
        l2 = "/".join(_fmt(plan.get(f"l2_{h}s")) for h in (1, 2, 3))
        hits = {None: "-", 0.0: "no"}.get(plan.get("plan_collision"), "yes")
        return [
            f"plan {k + 1}, expert in green: PDMS {_fmt(plan.get('pdms'))}  EPDMS {_fmt(plan.get('epdms'))}  "
            f"EP {_fmt(plan.get('ep'))}  EC {_fmt(plan.get('ec'))}",
            f"L2 to it at 1/2/3 s {l2} m   poses on a logged box: {hits}",
        ]

    def _legend(self, image: np.ndarray) -> None:
        size = self.config.size
        items = [
            ("ego", EGO),
            ("vehicle", VEHICLE),
            ("static", STATIC),
            ("route", ROUTE),
            ("plan", PLAN),
            ("modes", MODE),
        ]
        self._blend(image, lambda layer: cv2.rectangle(layer, (0, size - 24), (size, size), (0, 0, 0), -1), 0.6)
        x = 8
        for label, colour in items:
            cv2.rectangle(image, (x, size - 17), (x + 12, size - 7), colour, -1)
            cv2.putText(image, label, (x + 16, size - 8), FONT, 0.42, TEXT, 1, cv2.LINE_AA)
            x += 16 + cv2.getTextSize(label, FONT, 0.42, 1)[0][0] + 12
        bar = int(round(10.0 / self.config.resolution))  # a 10 m scale bar
        cv2.line(image, (size - 8 - bar, size - 12), (size - 8, size - 12), TEXT, 2)
        cv2.putText(image, "10 m", (size - 8 - bar - 40, size - 8), FONT, 0.42, TEXT, 1, cv2.LINE_AA)

    def steps(self) -> range:
        return range(0, len(self.trace), self.config.every)


def _fmt(value: Any) -> str:
    return "-" if value is None else f"{float(value):.2f}"


def check_output(out: str | Path) -> None:
    """Refuse an output that cannot be written before any frame is drawn (or any episode is played): an
    unknown suffix, or .mp4 without the optional ffmpeg binary (the `video` extra)."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise UserError(f"cannot write '{out}': the output must end in {' or '.join(FORMATS)}")
    if out.suffix.lower() == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise UserError(f"cannot write '{out}': MP4 needs ffmpeg: pip install 'simbench[video]' (or write a .gif)")


def render_trace(trace: Trace, out: str | Path, config: RenderConfig = RenderConfig()) -> int:
    """Write the animation of `trace` to `out` (.gif or .mp4); returns the number of frames."""
    out = Path(out)
    check_output(out)
    renderer = FrameRenderer(trace, config)
    frames = [renderer.frame(step) for step in renderer.steps()]
    fps = 1.0 / (trace.dt * config.every)
    make_folder(out.parent, "--out")
    import imageio.v2 as imageio

    if out.suffix.lower() == ".gif":
        imageio.mimwrite(out, frames, format="GIF", duration=1000.0 / fps, loop=0)
        return len(frames)
    try:
        with imageio.get_writer(out, format="FFMPEG", fps=fps, codec="libx264", quality=7) as writer:
            for frame in frames:
                writer.append_data(frame)
    except (OSError, RuntimeError) as error:
        raise UserError(f"the MP4 writer failed ({error}); write a .gif instead") from None
    return len(frames)


def load_trace(path: str | Path) -> Trace:
    """A saved trace, with a user error (not a traceback) for a missing or unreadable file."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"trace file not found: {path}")
    try:
        return Trace.load(path)
    except (OSError, ValueError, KeyError, json.JSONDecodeError) as error:
        raise UserError(f"{path} is not a simbench trace (.npz): {error}") from None
