"""Planning vocabulary: k-means anchors of expert trajectories, 6 per driving command (18 in all)."""

from __future__ import annotations

import numpy as np

MODES_PER_COMMAND = 6
N_COMMANDS = 3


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


def build_vocabulary(plans: np.ndarray, commands: np.ndarray, seed: int = 0) -> np.ndarray:
    """Anchors [3 * 6, 8, 3] (x, y, heading), grouped by command; a command with too few samples
    borrows the trajectories of all commands."""
    xy = plans[..., :2].reshape(len(plans), -1)
    anchors = []
    for command in range(N_COMMANDS):
        subset = xy[commands == command]
        if len(subset) < MODES_PER_COMMAND * 3:
            subset = xy
        centres = kmeans(subset, MODES_PER_COMMAND, seed + command).reshape(MODES_PER_COMMAND, -1, 2)
        anchors.append(np.concatenate([centres, _headings(centres)[..., None]], -1))
    return np.concatenate(anchors).astype(np.float32)


def _headings(xy: np.ndarray) -> np.ndarray:
    """Heading of each pose from the direction of travel (the first from the origin)."""
    previous = np.concatenate([np.zeros_like(xy[:, :1]), xy[:, :-1]], axis=1)
    delta = xy - previous
    return np.arctan2(delta[..., 1], delta[..., 0] + 1e-6)


def command_modes(command: int) -> slice:
    return slice(command * MODES_PER_COMMAND, (command + 1) * MODES_PER_COMMAND)
