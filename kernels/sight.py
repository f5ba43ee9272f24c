"""Line of sight on a raster: whether a straight segment crosses only free cells.

A receptive field does not reach through a wall: the sensory bump drives a cell only when the
segment from the cell's centre to the bump's centre stays in free space. The walk visits every
raster cell the segment passes through, in order (Amanatides & Woo's traversal), so a wall one
raster cell thick is never skipped.
"""

import warp as wp

from .navigation import FreeSpace
from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)

FAR = wp.constant(1.0e30)


@wp.func
def cell_is_free(space: FreeSpace, ix: int, iy: int):
    if ix < 0 or iy < 0 or iy >= space.free.shape[0] or ix >= space.free.shape[1]:
        return False
    return space.free[iy, ix] != wp.uint8(0)


@wp.func
def axis_walk(g: float, d: float):
    """(first crossing of a cell border along t in [0, 1], t between crossings) on one axis."""
    if d > 0.0:
        return wp.vec2((wp.floor(g) + 1.0 - g) / d, 1.0 / d)
    if d < 0.0:
        return wp.vec2((wp.floor(g) - g) / d, -1.0 / d)
    return wp.vec2(FAR, FAR)


@wp.func
def in_sight(space: FreeSpace, a: wp.vec2, b: wp.vec2):
    """True when every raster cell on the segment a-b is free."""
    ga = (a - space.origin) * space.inv_cell
    gb = (b - space.origin) * space.inv_cell
    ix = int(wp.floor(ga[0]))
    iy = int(wp.floor(ga[1]))
    ex = int(wp.floor(gb[0]))
    ey = int(wp.floor(gb[1]))
    d = gb - ga
    sx = int(1)
    if d[0] < 0.0:
        sx = -1
    sy = int(1)
    if d[1] < 0.0:
        sy = -1
    wx = axis_walk(ga[0], d[0])
    wy = axis_walk(ga[1], d[1])
    tx = wx[0]
    ty = wy[0]
    crossings = wp.abs(ex - ix) + wp.abs(ey - iy)
    if not cell_is_free(space, ix, iy):
        return False
    for _k in range(crossings):
        if tx < ty:
            ix += sx
            tx += wx[1]
        else:
            iy += sy
            ty += wy[1]
        if not cell_is_free(space, ix, iy):
            return False
    return True
