"""Planning vocabulary: k-means anchors of expert trajectories, 6 per driving command (18 in all)."""

from __future__ import annotations

import numpy as np

MODES_PER_COMMAND = 6
N_COMMANDS = 3
STANDSTILL_M = 1.0  # a plan whose last pose is nearer than this stands still
VOCABULARIES = ("kmeans", "standstill")


def kmeans(points: np.ndarray, k: int, seed: int, iterations: int = 50) -> np.ndarray:
    """Plain Lloyd k-means with k-means++ seeding; deterministic given the seed."""
    rng = np.random.default_rng(seed)
    centres = [points[rng.integers(len(points))]]
    for _ in range(1, k):
        d2 = np.min([np.sum((points - c) ** 2, axis=1) for c in centres], axis=0)
        centres.append(points[rng.choice(len(points), p=d2 / d2.sum())] if d2.sum() > 0 else centres[-1])
    centres = np.array(centres)
    for _ in range(iterations):
        assign = np.argmin(((points[:, None] - centres[None]) ** 2).sum(-1), axis=1)
        for j in range(k):
            if (assign == j).any():
                centres[j] = points[assign == j].mean(axis=0)
    return centres


def build_vocabulary(plans: np.ndarray, commands: np.ndarray, seed: int = 0, kind: str = "kmeans") -> np.ndarray:
    """Anchors [3 * 6, 8, 3] (x, y, heading), grouped by command; a command with too few samples
    borrows the trajectories of all commands.

    ``kmeans``: 6 k-means centres of each command's plans. ``standstill``: a standstill anchor (every
    pose at the origin) and 5 k-means centres of the plans that move. Plain k-means spends a command's
    modes on the fast plans and puts standing and driving off from standing into one slow mode, whose
    L1-fitted offsets then give the frequent answer (stand) to both; with its own standstill anchor,
    driving off becomes a choice between modes."""
    if kind not in VOCABULARIES:
        raise ValueError(f"vocabulary {kind!r}: expected one of {', '.join(VOCABULARIES)}")
    standstill = kind == "standstill"
    xy = plans[..., :2].reshape(len(plans), -1)
    moving = np.linalg.norm(plans[:, -1, :2], axis=-1) >= STANDSTILL_M
    if standstill and moving.any():
        xy, commands = xy[moving], commands[moving]
    n_centres = MODES_PER_COMMAND - standstill
    anchors = []
    for command in range(N_COMMANDS):
        subset = xy[commands == command]
        if len(subset) < n_centres * 3:
            subset = xy
        centres = kmeans(subset, n_centres, seed + command).reshape(n_centres, -1, 2)
        if standstill:
            centres = np.concatenate([np.zeros_like(centres[:1]), centres])
        anchors.append(np.concatenate([centres, _headings(centres)[..., None]], -1))
    return np.concatenate(anchors).astype(np.float32)


def _headings(xy: np.ndarray) -> np.ndarray:
    """Heading of each pose from the direction of travel (the first from the origin)."""
    previous = np.concatenate([np.zeros_like(xy[:, :1]), xy[:, :-1]], axis=1)
    delta = xy - previous
    return np.arctan2(delta[..., 1], delta[..., 0] + 1e-6)


def command_modes(command: int) -> slice:
    return slice(command * MODES_PER_COMMAND, (command + 1) * MODES_PER_COMMAND)
