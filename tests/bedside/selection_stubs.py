"""Shared by the selection tests: TOC's stored pair for bathing the legs and a two-sample
stand-in for a lookup (``feature_names_``, ``results_``, ``X_``, ``predict_index``)."""

from __future__ import annotations

import numpy as np

# taskcentric toc optimize --task bathing_legs --env bed --person mannequin --budget quick
# --method toc --seed 1: a pair, one configuration on each side of the bed (reach 1)
PAIR = [
    {"base": {"x": 1.6950008920600779, "y": -0.9272443025019182, "theta": 0.11444697261973101},
     "torso": 0.22754762467802453,
     "bed": {"height": 0.045804419970318797, "head_rest_deg": 53.93914887604026}},
    {"base": {"x": 1.6143465453968633, "y": 0.9331900773263238, "theta": 3.2796963744365826},
     "torso": 0.22608638227362854,
     "bed": {"height": 0.07652067995476519, "head_rest_deg": 26.27226503086441}},
]  # fmt: skip


class StubLookup:
    """Two samples of the person's offset across the bed, each with its stored set."""

    feature_names_ = ["person/offset_x", "person/offset_y"]

    def __init__(self, sets):
        self.results_ = [{"configs": s, "score": 1.0} for s in sets]
        self.X_ = np.array([[0.0, 0.0], [0.0, 0.15]])

    def predict_index(self, rows):
        d = np.linalg.norm(self.X_[None, :, :] - np.asarray(rows)[:, None, :], axis=2)
        return d.argmin(axis=1)
