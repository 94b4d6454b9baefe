import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from taskcentric.errors import InvalidInputError
from taskcentric.models.scene import Scene
from taskcentric.tasks import load_task
from taskcentric.toc import figures
from taskcentric.toc.scoring import TocScorer, combine

# A base pose known to reach every wiping_mouth goal in the bed room.
GOOD = {
    "base_x": 0.88,
    "base_y": -0.89,
    "base_theta": 0.0,
    "torso": 0.27,
    "bed/height": 0.0,
    "bed/head_rest": math.radians(57.0),
}
# Coarse grid with GOOD's position on it: x 0.28 + 0.15 i, y -1.64 + 0.15 j.
GRID = {"x_range": (0.28, 2.08), "y_range": (-1.64, 1.0), "step": 0.15, "thetas": 8}


@pytest.fixture(scope="module")
def task():
    return load_task("wiping_mouth")


@pytest.fixture(scope="module")
def scorer(task):
    return TocScorer(Scene("bed", "male_50th", variant="optimization"), task)


@pytest.fixture(scope="module")
def exact():
    return Scene("bed", "male_50th", variant="exact")


@pytest.fixture(scope="module")
def smap(scorer):
    return figures.score_map(scorer, GOOD, **GRID)


def _cell(smap, x, y):
    i, j = int(np.argmin(abs(smap.ys - y))), int(np.argmin(abs(smap.xs - x)))
    assert abs(smap.xs[j] - x) < 1e-6 + 0.075 and abs(smap.ys[i] - y) < 1e-6 + 0.075
    return i, j


def test_score_map_shapes(smap):
    ny, nx = smap.ys.size, smap.xs.size
    assert (nx, ny) == (13, 18)
    for a in (smap.toc, smap.reach, smap.best_theta):
        assert a.shape == (ny, nx)
    assert smap.thetas.size == 8
    assert np.all((smap.reach >= 0) & (smap.reach <= 1 + 1e-9))
    # TOC is negative exactly where nothing is reached
    assert np.array_equal(smap.toc < 0, smap.reach == 0)


def test_score_map_known_good_pose(smap):
    i, j = _cell(smap, 0.88, -0.89)
    assert smap.toc[i, j] >= 1.0
    assert smap.reach[i, j] == pytest.approx(1.0)


def test_score_map_on_bed_is_infeasible(smap):
    for x, y in ((1.48, 0.01), (1.03, -0.14), (1.78, 0.31)):
        i, j = _cell(smap, x, y)
        assert smap.toc[i, j] < 0
        assert smap.reach[i, j] == 0


def test_score_map_best_theta_reproduces_cell(smap, scorer):
    i, j = _cell(smap, 0.88, -0.89)
    c = {**GOOD, "base_x": smap.xs[j], "base_y": smap.ys[i], "base_theta": smap.best_theta[i, j]}
    cs = scorer.score_config(c)
    assert combine([cs], scorer.weights).score == pytest.approx(smap.toc[i, j])


def test_score_map_is_reproducible(smap, scorer):
    again = figures.score_map(scorer, GOOD, **GRID)
    for name in ("xs", "ys", "toc", "reach", "best_theta"):
        assert np.array_equal(getattr(smap, name), getattr(again, name)), name


@pytest.mark.parametrize(
    ("kw", "match"),
    [({"step": 0.0}, "step"), ({"thetas": 0}, "thetas"), ({"x_range": (1.0, 0.0)}, "x_range")],
)
def test_score_map_rejects_bad_grids(scorer, kw, match):
    with pytest.raises(InvalidInputError, match=match):
        figures.score_map(scorer, GOOD, **{**GRID, **kw})


def _load(path: Path, min_bytes: int = 10_000) -> np.ndarray:
    assert path.is_file() and path.stat().st_size > min_bytes
    return imread(path)[..., :3]


def test_render_configs_png(tmp_path, exact, task, scorer):
    other = {**GOOD, "base_x": 1.3, "base_y": 0.9, "base_theta": -math.pi / 2}
    reached = [cs.reached for cs in scorer.score_configs([GOOD, other])]
    w, h = 320, 240
    out = figures.render_configs_png(
        exact, task, [GOOD, other], tmp_path / "c.png", width=w, height=h, reached=reached
    )
    img = _load(out)
    assert img.shape[1] / img.shape[0] == pytest.approx(2 * w / (h + figures.CAPTION_PX), rel=0.02)
    # both panels show a picture, not a flat fill
    for k in range(2):
        panel = img[:h, k * img.shape[1] // 2 : (k + 1) * img.shape[1] // 2]
        assert panel.std() > 0.05


def test_render_configs_png_accepts_result_json_configs(tmp_path, exact, task):
    c = {
        "base": {"x": 0.88, "y": -0.89, "theta": 0.0},
        "torso": 0.27,
        "bed": {"height": 0.0, "head_rest_deg": 57.0},
    }
    out = figures.render_configs_png(
        exact, task, [c], tmp_path / "one.png", width=200, height=150, titles=["wiping mouth"]
    )
    img = _load(out, 3_000)
    assert img[:150].std() > 0.05
    assert img.shape[1] / img.shape[0] == pytest.approx(200 / (150 + figures.CAPTION_PX), rel=0.02)


def test_render_configs_png_rejects_mismatched_titles(tmp_path, exact, task):
    with pytest.raises(InvalidInputError, match="titles"):
        figures.render_configs_png(exact, task, [GOOD], tmp_path / "x.png", titles=["a", "b"])


def test_score_map_png(tmp_path, smap, exact, task):
    out = figures.score_map_png(smap, exact, task, tmp_path / "m.png", configs=[GOOD])
    img = _load(out)
    assert img.shape[1] > img.shape[0]  # two panels side by side over a taller-than-wide map
    # each half holds coloured (reached) cells: saturated pixels, not only grey/black/white
    sat = img.max(axis=2) - img.min(axis=2)
    half = img.shape[1] // 2
    assert (sat[:, :half] > 0.3).mean() > 0.005
    assert (sat[:, half:] > 0.3).mean() > 0.005


def test_furniture_footprints_cover_the_bed(exact):
    exact.configure(GOOD)
    polys = figures.furniture_footprints(exact)
    assert len(polys) >= 3
    allp = np.concatenate(polys)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    # the bed spans the bed cells tested above, and stays clear of the good base pose
    assert lo[0] < 1.03 and hi[0] > 1.78 and lo[1] < -0.14 and hi[1] > 0.31
    assert lo[1] > -0.89
