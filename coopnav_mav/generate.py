"""Seeded map generators: the thesis's random simple maps, and larger worlds.

Every generator takes a ``random.Random`` seeded by the caller (Python's Mersenne Twister
gives the same stream on every platform and version) and returns a mission TOML text
that ``load_config`` reads. A map is redrawn until a feasible path joins start and
target, so every generated map is solvable; the draws depend only on the seed. The
named maps and families built from them are in ``coopnav_mav.families``.
"""

from __future__ import annotations

import itertools
import random
import tomllib
from collections.abc import Callable

from coopnav_mav.config import ConfigError, MissionConfig, parse_config
from coopnav_mav.config.ranges import MAP_SIDE
from coopnav_mav.errors import UserError
from coopnav_mav.grid import Coord

MAX_DRAWS = 200
Rect = tuple[int, int, int, int]  # corner x, corner y, length, height


def simple(rng: random.Random, size: int = 10, obstacles: int = 5) -> str:
    """The thesis's simple environment: size x size, ``obstacles`` distinct 1 x 1
    obstacles with x and y drawn uniformly from 3 .. size - 2, start (1, 1), target
    (size, size)."""
    if size < 5 or obstacles > (size - 4) ** 2:
        raise UserError(
            f"a simple map of size {size} cannot hold {obstacles} distinct "
            f"obstacles in 3 .. {size - 2}"
        )

    def draw() -> list[Rect]:
        cells: list[Coord] = []
        while len(cells) < obstacles:
            c = (rng.randint(3, size - 2), rng.randint(3, size - 2))
            if c not in cells:
                cells.append(c)
        return [(x, y, 1, 1) for x, y in cells]

    return _feasible(
        lambda: _rects_toml(size, size, draw()),
        f"simple environment {size} x {size}: five random 1 x 1 obstacles",
    )


def rectangles(
    rng: random.Random, width: int, height: int, density: float, max_side: int | None = None
) -> str:
    """Random non-overlapping rectangles (sides 1 .. ``max_side``) until obstacles cover
    ``density`` of the map; start (1, 1), target (width, height) stay clear."""
    if not 0 <= density <= 0.6:
        raise UserError(f"--density must lie between 0 and 0.6, not {density}")
    side = max_side or max(2, min(width, height) // 8)
    goal = density * width * height

    def draw() -> list[Rect]:
        return _place(
            rng, width, height, (1, side), 50 * width * height, lambda covered, _: covered >= goal
        )

    return _feasible(
        lambda: _rects_toml(width, height, draw()),
        f"random rectangles, {width} x {height}, density {density}",
    )


def boxes(
    rng: random.Random,
    width: int,
    height: int,
    count: tuple[int, int] = (4, 10),
    sides: tuple[int, int] = (1, 9),
) -> str:
    """Open maps with a few large obstacles: ``count`` non-overlapping rectangles with
    sides drawn from ``sides``, free to touch each other and the border; start (1, 1) and
    target (width, height) stay clear; free-space threshold 4."""
    if width < 2 or height < 2:
        raise UserError(f"a boxes map must be at least 2 x 2, not {width} x {height}")

    def draw() -> list[Rect]:
        want = rng.randint(*count)
        return _place(rng, width, height, sides, 1000, lambda _, placed: placed == want)

    return _feasible(
        lambda: _rects_toml(width, height, draw(), threshold=4),
        f"boxes {width} x {height}: {count[0]}-{count[1]} rectangles, sides {sides[0]}-{sides[1]}",
    )


def _place(
    rng: random.Random,
    width: int,
    height: int,
    sides: tuple[int, int],
    tries: int,
    enough: Callable[[int, int], bool],
) -> list[Rect]:
    """Rectangles with sides drawn from ``sides`` (clipped to the map) at random places,
    skipping any that overlaps one already placed or covers start (1, 1) or target
    (width, height), until ``enough(cells covered, rectangles placed)`` or ``tries``."""
    taken: set[Coord] = set()
    rects: list[Rect] = []
    for _ in range(tries):
        if enough(len(taken), len(rects)):
            break
        lx, ly = min(rng.randint(*sides), width), min(rng.randint(*sides), height)
        x, y = rng.randint(1, width - lx + 1), rng.randint(1, height - ly + 1)
        cells = {(i, j) for i in range(x, x + lx) for j in range(y, y + ly)}
        if cells & taken or (1, 1) in cells or (width, height) in cells:
            continue
        taken |= cells
        rects.append((x, y, lx, ly))
    return rects


def uniform(
    rng: random.Random, width: int, height: int, density: tuple[float, float] = (0.1, 0.3)
) -> str:
    """Scattered obstacles: every cell but start (1, 1) and target (width, height) is an
    obstacle with probability p, p drawn once per map from ``density``; threshold 4."""
    if not 0 <= density[0] <= density[1] <= 0.6:
        raise UserError(f"uniform densities must satisfy 0 <= low <= high <= 0.6, not {density}")

    def draw() -> list[str]:
        p = rng.uniform(*density)
        rows = [["#" if rng.random() < p else "." for _ in range(width)] for _ in range(height)]
        rows[0][0] = rows[-1][-1] = "."  # rows[0] is y = 1 here; reversed below
        return ["".join(r) for r in reversed(rows)]

    return _feasible(
        lambda: _rows_toml(draw(), threshold=4),
        f"uniform {width} x {height}: each cell an obstacle with probability "
        f"{density[0]:g}-{density[1]:g}",
    )


def maze(rng: random.Random, width: int, height: int, depth: int, corridor: int = 3) -> str:
    """A maze of corridors ``corridor`` cells wide: one winding route from start (1, 1)
    to target (width, height) with dead-end branches of up to ``depth`` maze cells off
    it (a maze cell spans corridor + 1 grid cells); unused maze cells are solid."""
    pitch = corridor + 1
    nx, ny = (width + 1) // pitch, (height + 1) // pitch
    if nx < 2 or ny < 2 or depth < 1:
        raise UserError(
            f"a {width} x {height} maze with corridor {corridor} needs width and "
            f"height >= {2 * pitch - 1} and --depth >= 1"
        )

    def draw() -> list[str]:
        links = _maze_links(rng, nx, ny, depth)
        open_ = [[False] * width for _ in range(height)]

        def span(i: int, n: int, size: int) -> range:
            return range(i * pitch, size if i == n - 1 else i * pitch + corridor)

        for (i, j), (k, m) in links:
            xs = range(
                min(span(i, nx, width).start, span(k, nx, width).start),
                max(span(i, nx, width).stop, span(k, nx, width).stop),
            )
            ys = range(
                min(span(j, ny, height).start, span(m, ny, height).start),
                max(span(j, ny, height).stop, span(m, ny, height).stop),
            )
            for y in ys:
                for x in xs:
                    open_[y][x] = True
        return ["".join("." if c else "#" for c in row) for row in reversed(open_)]

    return _feasible(
        lambda: _rows_toml(draw()),
        f"maze {width} x {height}, corridors {corridor} wide, dead ends up to "
        f"{depth} maze cells deep",
    )


def city(
    rng: random.Random,
    width: int,
    height: int,
    block: int = 6,
    street: int = 2,
    closed: float = 0.25,
) -> str:
    """A city-block street grid: blocks of about ``block`` cells (sizes jittered) between
    streets ``street`` cells wide, a fraction ``closed`` of street segments built over
    (closed streets make detours and dead ends); the outer ring of streets stays open."""
    pitch = block + street
    nx, ny = (width - street) // pitch, (height - street) // pitch
    if nx < 1 or ny < 1 or not 0 <= closed < 1:
        raise UserError(
            f"a {width} x {height} city needs room for one {block}-cell block "
            f"between {street}-cell streets, and 0 <= --closed < 1"
        )

    def draw() -> list[str]:
        solid = [[False] * width for _ in range(height)]

        def fill(x0: int, y0: int, x1: int, y1: int) -> None:
            for y in range(y0, y1):
                for x in range(x0, x1):
                    solid[y][x] = True

        for i in range(nx):
            for j in range(ny):
                x0, y0 = street + i * pitch, street + j * pitch
                shrink = [rng.randint(0, block // 4) for _ in range(4)]
                fill(x0 + shrink[0], y0 + shrink[1], x0 + block - shrink[2], y0 + block - shrink[3])
                if i + 1 < nx and rng.random() < closed:
                    fill(x0 + block, y0 + shrink[1], x0 + pitch, y0 + block - shrink[3])
                if j + 1 < ny and rng.random() < closed:
                    fill(x0 + shrink[0], y0 + block, x0 + block - shrink[2], y0 + pitch)
        return ["".join("#" if c else "." for c in row) for row in reversed(solid)]

    return _feasible(
        lambda: _rows_toml(draw()),
        f"city {width} x {height}: {block}-cell blocks, {street}-cell streets, "
        f"{closed:.0%} of street segments closed",
    )


def _maze_links(rng: random.Random, nx: int, ny: int, depth: int) -> list[tuple[Coord, Coord]]:
    """Links between maze cells: a random self-avoiding route from (0, 0) to the far
    corner (depth-first search), then branches of up to ``depth`` cells grown off it
    into unused cells; branches never meet, so each ends in a dead end."""
    goal = (nx - 1, ny - 1)

    def free_nbrs(c: Coord, used: set[Coord]) -> list[Coord]:
        x, y = c
        out = [(x + dx, y + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        return [n for n in out if 0 <= n[0] < nx and 0 <= n[1] < ny and n not in used]

    stack, used = [(0, 0)], {(0, 0)}
    while stack[-1] != goal:
        options = free_nbrs(stack[-1], used)
        if options:
            nxt = rng.choice(options)
            used.add(nxt)
            stack.append(nxt)
        else:
            stack.pop()
    route = stack
    used = set(route)
    links = list(itertools.pairwise(route))
    for start in rng.sample(route, len(route)):
        at = start
        for _ in range(depth):
            options = free_nbrs(at, used)
            if not options:
                break
            nxt = rng.choice(options)
            used.add(nxt)
            links.append((at, nxt))
            at = nxt
    return links


def _feasible(draw: Callable[[], str], description: str) -> str:
    """The first drawn map whose start and target are joined by a feasible path."""
    for _ in range(MAX_DRAWS):
        text = draw()
        if _parse(text) is not None:
            return f'description = "{description}."\n\n{text}'
    raise UserError(f"no feasible {description} in {MAX_DRAWS} draws; lower the density")


def _parse(text: str) -> MissionConfig | None:
    """The config of a generated TOML text, or None when the core rejects it (start or
    target in an obstacle, or no feasible path between them)."""
    try:
        return parse_config(tomllib.loads(text))
    except ConfigError:
        return None


def _rects_toml(width: int, height: int, rects: list[Rect], threshold: int = 1) -> str:
    lines = [f"[map]\nwidth = {width}\nheight = {height}\nobstacles = ["]
    lines += [
        f"  {{ corner = [{x}, {y}], length = {lx}, height = {ly} }}," for x, y, lx, ly in rects
    ]
    lines.append("]")
    return "\n".join(lines) + "\n" + _mission_toml(width, height, threshold)


def _rows_toml(rows: list[str], threshold: int = 1) -> str:
    body = "\n".join(f'  "{r}",' for r in rows)
    return f"[map]\nrows = [\n{body}\n]\n" + _mission_toml(len(rows[0]), len(rows), threshold)


def _mission_toml(width: int, height: int, threshold: int) -> str:
    return (
        f"\n[mission]\nstart = [1, 1]\ntarget = [{width}, {height}]\nradius = 3\n"
        f'free_space_threshold = {threshold}\ngraph = "known"\n'
    )


KINDS = ("simple", "rects", "boxes", "uniform", "maze", "city")


def generate(kind: str, seed: int, size: int, **options: float) -> str:
    """One map of ``kind`` (see ``KINDS``) from ``seed``, as mission TOML text; a size no
    map may have is refused before anything is drawn (every draw would be rejected)."""
    MAP_SIDE.check(size, "--size")
    rng = random.Random(f"{kind}:{size}:{seed}")
    if kind == "simple":
        return simple(rng, size)
    if kind == "rects":
        return rectangles(rng, size, size, options.get("density", 0.2))
    if kind == "boxes":
        return boxes(rng, size, size)
    if kind == "uniform":
        return uniform(rng, size, size)
    if kind == "maze":
        return maze(rng, size, size, int(options.get("depth", 3)), int(options.get("corridor", 3)))
    if kind == "city":
        return city(
            rng,
            size,
            size,
            int(options.get("block", 6)),
            int(options.get("street", 2)),
            options.get("closed", 0.25),
        )
    raise UserError(f"unknown map kind {kind!r}; choose one of {', '.join(KINDS)}")
