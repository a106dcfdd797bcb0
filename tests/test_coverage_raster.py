"""Coverage rasters (abm/coverage/kernels/raster.py and the free raster of
abm/coverage/world.py) against geometry: a static disk covers pi r^2, a disk swept
along a segment covers 2 r l + pi r^2 (both also as shapely unions of buffers),
within O(h perimeter); sector stamps are the cells shapely puts inside the
sector; stamping only the rim a moving disk enters counts the same cells."""

import math

import numpy as np
import pytest
import shapely

from heteroswarm.abm.coverage.config import load_config
from heteroswarm.abm.coverage.kernels.raster import stamp_disk, stamp_sector
from heteroswarm.abm.coverage.world import free_raster

H = 0.5


def blank(n=200):
    return np.full((n, n), -1, np.int32), np.ones((n, n), np.uint8)


def disk_stamp(stamp, free, x, y, r, step):
    # a full-circle sector is a disk: both stamping routines are exercised
    return stamp_sector(x, y, 1.0, 0.0, math.pi, -1.0, 0.0, r, H, stamp, free, step)


@pytest.mark.parametrize("r", [3.0, 6.0, 12.0])
def test_a_static_disk_covers_pi_r_squared(r):
    stamp, free = blank()
    ever, now = disk_stamp(stamp, free, 50.3, 49.7, r, 0)
    area = ever * H * H
    tol = H * 2 * math.pi * r  # one cell's width around the rim
    assert ever == now
    assert area == pytest.approx(math.pi * r * r, abs=tol)
    assert area == pytest.approx(shapely.Point(50.3, 49.7).buffer(r, 256).area, abs=tol)
    stamp2, _ = blank()
    assert stamp_disk(50.3, 49.7, r, H, stamp2, free, 0) == (ever, now)
    assert np.array_equal(stamp == 0, stamp2 == 0)


def test_a_swept_disk_covers_the_capsule():
    r, length = 4.0, 30.0
    stamp, free = blank()
    xs = np.linspace(20.0, 20.0 + length, 121)
    ever = 0
    for step, x in enumerate(xs):
        e, now = disk_stamp(stamp, free, x, 60.2, r, step)
        ever += e
        assert now >= int(math.pi * r * r / (H * H) * 0.8)  # the union of this step alone
    area = ever * H * H
    capsule = 2 * r * length + math.pi * r * r
    union = shapely.unary_union([shapely.Point(x, 60.2).buffer(r, 64) for x in xs]).area
    tol = H * (2 * length + 2 * math.pi * r)
    assert area == pytest.approx(capsule, abs=tol)
    assert area == pytest.approx(union, abs=tol)
    assert ever == np.sum(stamp >= 0)


@pytest.mark.parametrize("th,half", [(0.4, math.pi / 4), (-2.5, 1.0), (math.pi / 2, 0.3)])
def test_sector_stamps_are_the_cells_inside_the_shapely_sector(th, half):
    stamp, free = blank(60)
    ax, ay, r0, r1 = 15.2, 14.9, 0.5, 6.0
    ever, _ = stamp_sector(ax, ay, math.cos(th), math.sin(th), half, math.cos(half), r0, r1, H,
                           stamp, free, 3)
    ang = np.linspace(th - half, th + half, 4000)
    ring = np.vstack([np.column_stack([ax + r1 * np.cos(ang), ay + r1 * np.sin(ang)]),
                      np.column_stack([ax + r0 * np.cos(ang[::-1]), ay + r0 * np.sin(ang[::-1])])])
    poly = shapely.Polygon(ring)
    cx, cy = np.meshgrid((np.arange(60) + 0.5) * H, (np.arange(60) + 0.5) * H)
    inside = shapely.contains_xy(poly, cx, cy)
    near_edge = shapely.distance(poly.exterior, shapely.points(cx, cy)) < 1e-3
    got = stamp == 3
    assert np.array_equal(got[~near_edge], inside[~near_edge])
    assert ever == got.sum()


def test_stamping_only_the_rim_counts_the_same_cells_as_the_whole_disk():
    rng = np.random.default_rng(4)
    full, free = blank()
    rim, _ = blank()
    x, y = 50.0, 50.0
    tot_full = tot_rim = 0
    for step in range(400):
        nx, ny = x + rng.uniform(-0.3, 0.3), y + rng.uniform(-0.3, 0.3)
        tot_full += stamp_disk(nx, ny, 10.0, H, full, free, step)[0]
        inner = -1.0 if step == 0 else 10.0 - math.hypot(nx - x, ny - y)
        tot_rim += stamp_disk(nx, ny, 10.0, H, rim, free, step, inner)[0]
        x, y = nx, ny
        assert tot_full == tot_rim
    assert np.array_equal(full >= 0, rim >= 0)


def test_free_cells_are_the_workspace_minus_the_obstacles():
    cfg = load_config(None, {"coverage.cell_m": 0.5, "obstacles.a": [[20, 20], [40, 22], [35, 45]],
                             "obstacles.b": [[60, 10], [80, 10], [80, 30], [60, 30]]})
    free = free_raster(cfg)
    area = 100.0 * 100.0 - shapely.union_all([shapely.Polygon(p) for p in cfg.obstacles.values()]).area
    perim = sum(shapely.Polygon(p).length for p in cfg.obstacles.values())
    assert free.sum() * 0.25 == pytest.approx(area, abs=0.5 * perim)
    assert free.shape == (200, 200)


def brute_sector(stamp, free, ax, ay, ct, st, cos_half, rmin, rmax, cell, step):
    """The per-cell rule of stamp_sector over every cell of the raster (numpy, no bounding
    box): the same arithmetic, so the same cells to the bit."""
    ny, nx = stamp.shape
    dx = (np.arange(nx) + 0.5) * cell - ax
    dy = (np.arange(ny) + 0.5) * cell - ay
    dx, dy = np.meshgrid(dx, dy)
    r2 = dx * dx + dy * dy
    dot = dx * ct + dy * st
    if cos_half > 0.0:
        ang = (dot >= 0.0) & (dot * dot >= r2 * (cos_half * cos_half))
    else:
        ang = dot >= np.sqrt(r2) * cos_half
    hit = (r2 <= rmax * rmax) & (r2 >= rmin * rmin) & ang & (free != 0) & (stamp != step)
    ever = int(np.sum(hit & (stamp < 0)))
    out = np.where(hit, step, stamp).astype(stamp.dtype)
    return out, ever, int(hit.sum())


def test_sector_bounding_box_holds_every_cell_of_the_per_cell_rule():
    # random apexes (inside, on cell lines, off the raster), headings (axis-aligned
    # included), half angles under, at and over 90 degrees, prior stamps and blocked cells
    rng = np.random.default_rng(17)
    cell = 1.2
    base = rng.integers(-1, 4, (30, 30)).astype(np.int32)
    free = (rng.random((30, 30)) > 0.1).astype(np.uint8)
    for n in range(400):
        ax, ay = rng.uniform(-5.0, 41.0, 2)
        if n % 5 == 0:
            ax = cell * rng.integers(0, 30)
        th = rng.uniform(-math.pi, math.pi) if n % 7 else rng.integers(-2, 3) * math.pi / 2
        half = [math.pi / 4, rng.uniform(0.01, 1.55), math.pi / 2, rng.uniform(1.6, math.pi)][n % 4]
        rmin, rmax = rng.uniform(0.0, 1.0), rng.uniform(1.0, 9.0)
        ct, st, ch = math.cos(th), math.sin(th), math.cos(half)
        stamp = base.copy()
        want, ever, now = brute_sector(base, free, ax, ay, ct, st, ch, rmin, rmax, cell, 2)
        got = stamp_sector(ax, ay, ct, st, half, ch, rmin, rmax, cell, stamp, free, 2)
        assert got == (ever, now)
        assert np.array_equal(stamp, want)
