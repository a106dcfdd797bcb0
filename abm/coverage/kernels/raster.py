"""Coverage rasters inside numba (paper section 3.4, "average coverage").

The free workspace is a raster of square cells of side h (cell (i, j) has
its centre at ((i + 1/2) h, (j + 1/2) h)); a cell is inside a footprint
when its centre is. ``stamp[j, i]`` holds the last step that saw cell (i,
j) (-1: never), so one array gives both metrics: cells ever seen, and the
union seen at this step (each cell counted once however many agents see it).
"""

import math

import numba as nb

from abm.coverage.kernels.sensing import OUTSIDE, in_sector


@nb.njit(cache=True)
def _clip_range(lo, hi, cell, n):
    i0 = int(math.ceil(lo / cell - 0.5))
    i1 = int(math.floor(hi / cell - 0.5))
    return max(i0, 0), min(i1, n - 1)


@nb.njit(cache=True)
def stamp_sector(ax, ay, th, half, cos_half, rmin, rmax, cell, stamp, free, step):
    """Stamp the field of view (apex a, heading th, half-angle, ranges) at ``step``.

    Returns (new cells ever seen, cells newly seen at this step), free cells only.
    """
    # bounding box: apex, the arc's ends, and any axis extreme the arc passes
    lox = hix = ax
    loy = hiy = ay
    if half >= 0.5 * math.pi:
        lox = ax - rmax
        hix = ax + rmax
        loy = ay - rmax
        hiy = ay + rmax
    else:
        for s in (-1.0, 1.0):
            ex = ax + rmax * math.cos(th + s * half)
            ey = ay + rmax * math.sin(th + s * half)
            lox = min(lox, ex)
            hix = max(hix, ex)
            loy = min(loy, ey)
            hiy = max(hiy, ey)
        for q in range(4):
            ang = 0.5 * math.pi * q
            d = math.atan2(math.sin(ang - th), math.cos(ang - th))
            if abs(d) <= half:
                lox = min(lox, ax + rmax * math.cos(ang))
                hix = max(hix, ax + rmax * math.cos(ang))
                loy = min(loy, ay + rmax * math.sin(ang))
                hiy = max(hiy, ay + rmax * math.sin(ang))
    ny, nx = stamp.shape
    i0, i1 = _clip_range(lox, hix, cell, nx)
    j0, j1 = _clip_range(loy, hiy, cell, ny)
    new_ever = 0
    new_now = 0
    for j in range(j0, j1 + 1):
        cy = (j + 0.5) * cell
        for i in range(i0, i1 + 1):
            if free[j, i] == 0 or stamp[j, i] == step:
                continue
            cx = (i + 0.5) * cell
            if in_sector(cx, cy, ax, ay, th, cos_half, rmin, rmax) != OUTSIDE:
                if stamp[j, i] < 0:
                    new_ever += 1
                stamp[j, i] = step
                new_now += 1
    return new_ever, new_now


@nb.njit(cache=True)
def stamp_disk(ax, ay, radius, cell, stamp, free, step):
    """Stamp the closed disk of ``radius`` around a at ``step`` (relay cameras, tests).

    Returns (new cells ever seen, cells newly seen at this step), free cells only.
    """
    ny, nx = stamp.shape
    j0, j1 = _clip_range(ay - radius, ay + radius, cell, ny)
    r2 = radius * radius
    new_ever = 0
    new_now = 0
    for j in range(j0, j1 + 1):
        dy = (j + 0.5) * cell - ay
        rem = r2 - dy * dy
        if rem < 0.0:
            continue
        w = math.sqrt(rem)
        i0, i1 = _clip_range(ax - w, ax + w, cell, nx)
        for i in range(i0, i1 + 1):
            if free[j, i] == 0 or stamp[j, i] == step:
                continue
            dx = (i + 0.5) * cell - ax
            if dx * dx + dy * dy <= r2:
                if stamp[j, i] < 0:
                    new_ever += 1
                stamp[j, i] = step
                new_now += 1
    return new_ever, new_now
