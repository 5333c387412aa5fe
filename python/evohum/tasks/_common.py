"""Helpers the tasks share: altitudes, floor contacts and highest points."""

from __future__ import annotations

import numpy as np

from ..geometry import box_world_vertices
from ..model import Model
from ..sim import BatchResult

CM = 100.0  # the paper's fitness is in centimetres


def floor_contacts(result: BatchResult, model: Model, episode: int, geom_names: list[str]) -> list[str]:
    """Names (``link/box``) of the boxes touching the floor at the episode's end."""
    return [geom_names[g] for g in np.flatnonzero(result.final_ground_contact[episode])]


def geom_names(model: Model) -> list[str]:
    return [f"{b.link}/{b.name}" for b in model.boxes]


def highest_point(result: BatchResult, model: Model) -> np.ndarray:
    """Highest box corner (E,) m of each episode's final pose."""
    corners = box_world_vertices(result.final_links, model.link_names, model.boxes)  # (E, n_boxes, 8, 3)
    return corners[..., 2].max(axis=(1, 2))
