#!/usr/bin/env python3
"""Generates the project's own bundled CAD models (assets/obj_00000N.ply, assets/symmetries.json).

Standard library only (runs with Debian 12's python3). The output is deterministic: a re-run
writes byte-identical files.

Model convention (BOP): ASCII PLY, millimetres, origin at the centre of the axis-aligned
bounding box, closed surfaces, triangles counter-clockwise seen from outside, per-vertex outward
unit normals (vertices duplicated along sharp edges and colour seams), per-vertex RGBA colours.

  1 can      closed cylinder r 33 x 120 mm with a necked, recessed lid; red label band, yellow
             band and a white marker stripe (colours break the rotational symmetry, the
             geometry keeps it: continuous symmetry about z)
  2 box      cuboid 160 x 90 x 50 mm, each face another colour (geometric symmetries: the three
             180-degree rotations about x, y, z; the colours break them)
  3 mug      cup with outer wall, inner wall, bottom, rounded rim and a bent-tube handle joined
             to the body (one closed surface of genus 1); no symmetry
  4 bracket  L bracket with a chamfered leg and an off-centre cylindrical boss joined to the
             base plate; no symmetry
  5 pyramid  irregular pentagonal pyramid with an off-centre apex; no symmetry

Usage:
  python3 scripts/make_assets.py [--out DIR] [--check]   # write (default DIR: assets/), check
  python3 scripts/make_assets.py --check-only [--out DIR]  # check the files already in DIR

--check re-reads the written files and verifies them independently of the generator: exact
header, watertight per connected component (after joining vertices with identical coordinates
every undirected edge belongs to exactly two faces that use it in opposite directions), positive
enclosed volume per component, no degenerate faces, unit normals, face normals agreeing with
their vertex normals, bounding box centred at the origin, and that every symmetry listed in
symmetries.json maps the vertex set onto itself (and that objects without entries are not
symmetric under the 180-degree rotations about the axes).
"""
import argparse
import json
import math
import os
import sys

POS_DECIMALS = 5
NRM_DECIMALS = 6


# ----------------------------------------------------------------------------------------------
# small vector helpers


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    return math.sqrt(dot(a, a))


def normalize(a):
    n = norm(a)
    if n == 0.0:
        raise ValueError("zero-length normal")
    return (a[0] / n, a[1] / n, a[2] / n)


def area2d(poly):
    """Signed area (counter-clockwise positive) of a 2D polygon."""
    s = 0.0
    for k in range(len(poly)):
        x0, y0 = poly[k]
        x1, y1 = poly[(k + 1) % len(poly)]
        s += x0 * y1 - x1 * y0
    return 0.5 * s


def tri_area2d(a, b, c):
    return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))


# ----------------------------------------------------------------------------------------------
# mesh builder


class Mesh:
    def __init__(self, name):
        self.name = name
        self.verts = []  # (position, unit normal, rgba)
        self.faces = []
        self._keys = {}

    def vert(self, key, pos, normal, color):
        """Adds a vertex; a vertex with the same key (not None) is reused."""
        if key is not None and key in self._keys:
            return self._keys[key]
        self.verts.append((tuple(float(c) for c in pos), normalize(normal), tuple(color)))
        index = len(self.verts) - 1
        if key is not None:
            self._keys[key] = index
        return index

    def tri(self, a, b, c):
        """Adds a triangle, ordered so that it is counter-clockwise seen from the side its vertex
        normals point to (the normals are given as outward normals by every builder)."""
        pa, pb, pc = self.verts[a][0], self.verts[b][0], self.verts[c][0]
        fn = cross(sub(pb, pa), sub(pc, pa))
        area = 0.5 * norm(fn)
        if area < 1e-6:
            raise ValueError("%s: degenerate triangle %s %s %s" % (self.name, pa, pb, pc))
        vn = add(add(self.verts[a][1], self.verts[b][1]), self.verts[c][1])
        cosine = dot(fn, vn) / (norm(fn) * norm(vn))
        if abs(cosine) < 0.3:
            raise ValueError("%s: face normal disagrees with vertex normals at %s" % (self.name, pa))
        if cosine < 0.0:
            b, c = c, b
        self.faces.append((a, b, c))

    def quad(self, a, b, c, d):
        self.tri(a, b, c)
        self.tri(a, c, d)

    def centre(self):
        """Moves the origin to the centre of the axis-aligned bounding box."""
        lo = [min(v[0][k] for v in self.verts) for k in range(3)]
        hi = [max(v[0][k] for v in self.verts) for k in range(3)]
        c = tuple(0.5 * (lo[k] + hi[k]) for k in range(3))
        self.verts = [(sub(p, c), n, col) for (p, n, col) in self.verts]
        return c


def fmt(value, decimals):
    s = "%.*f" % (decimals, value)
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s


def ply_text(mesh):
    lines = [
        "ply",
        "format ascii 1.0",
        "element vertex %d" % len(mesh.verts),
        "property float x",
        "property float y",
        "property float z",
        "property float nx",
        "property float ny",
        "property float nz",
        "property uchar red",
        "property uchar green",
        "property uchar blue",
        "property uchar alpha",
        "element face %d" % len(mesh.faces),
        "property list uchar int vertex_indices",
        "end_header",
    ]
    for p, n, col in mesh.verts:
        lines.append(" ".join([fmt(c, POS_DECIMALS) for c in p] + [fmt(c, NRM_DECIMALS) for c in n]
                              + ["%d" % c for c in col]))
    for f in mesh.faces:
        lines.append("3 %d %d %d" % f)
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# surfaces


def rgba(r, g, b):
    return (r, g, b, 255)


def line_pts(p0, p1, segments):
    return [(p0[0] + (p1[0] - p0[0]) * k / segments, p0[1] + (p1[1] - p0[1]) * k / segments)
            for k in range(segments + 1)]


def arc_pts(centre, radius, a0_deg, a1_deg, segments, convex):
    """Profile arc with exact normals: away from the centre when convex, towards it otherwise."""
    pts = []
    for k in range(segments + 1):
        a = math.radians(a0_deg + (a1_deg - a0_deg) * k / segments)
        c, s = math.cos(a), math.sin(a)
        sign = 1.0 if convex else -1.0
        pts.append((centre[0] + radius * c, centre[1] + radius * s, sign * c, sign * s))
    return pts


class Lathe:
    """Surface of revolution about the z axis through `centre` (x, y) with n angular segments.

    The profile is a list of strips in the (r, z) half plane, traversed counter-clockwise around
    the material (so the outward normal of a segment is (dz, -dr)); each strip has smooth normals
    and strips meet at sharp edges (duplicated vertices). A point with r = 0 is a pole."""

    def __init__(self, mesh, name, n, strips, centre=(0.0, 0.0)):
        self.mesh, self.name, self.n = mesh, name, n
        self.cx, self.cy = centre
        self.cs = [(math.cos(2.0 * math.pi * i / n), math.sin(2.0 * math.pi * i / n)) for i in range(n)]
        self.strips = []
        for pts, color in strips:
            rz = [(round(p[0], 9), round(p[1], 9)) for p in pts]
            seg_n = []
            for k in range(len(rz) - 1):
                dr, dz = rz[k + 1][0] - rz[k][0], rz[k + 1][1] - rz[k][1]
                ln = math.hypot(dr, dz)
                seg_n.append((dz / ln, -dr / ln))
            nrm = []
            for k, p in enumerate(pts):
                around = [seg_n[m] for m in (k - 1, k) if 0 <= m < len(seg_n)]
                guess = (sum(a[0] for a in around), sum(a[1] for a in around))
                if len(p) == 4:
                    if p[2] * guess[0] + p[3] * guess[1] <= 0.0:
                        raise ValueError("%s: profile normal points inwards" % name)
                    nrm.append((p[2], p[3]))
                else:
                    ln = math.hypot(guess[0], guess[1])
                    nrm.append((guess[0] / ln, guess[1] / ln))
            self.strips.append((rz, nrm, color))

    def pos(self, r, z, i):
        if r == 0.0:
            return (self.cx, self.cy, z)
        c, s = self.cs[i % self.n]
        return (self.cx + r * c, self.cy + r * s, z)

    def z(self, k, jp):
        return self.strips[k][0][jp][1]

    def color(self, k, i, j):
        color = self.strips[k][2]
        return color(i % self.n, j) if callable(color) else color

    def vertex(self, k, i, jp, col):
        (r, z), (nr, nz) = self.strips[k][0][jp], self.strips[k][1][jp]
        if r == 0.0:
            if abs(nr) > 1e-9:
                raise ValueError("%s: pole with a slanted normal" % self.name)
            return self.mesh.vert((self.name, k, "pole", jp, col), self.pos(r, z, 0),
                                  (0.0, 0.0, 1.0 if nz > 0 else -1.0), col)
        c, s = self.cs[i % self.n]
        return self.mesh.vert((self.name, k, i % self.n, jp, col), self.pos(r, z, i),
                              (nr * c, nr * s, nz), col)

    def build(self, skip=None):
        for k, (rz, _, _) in enumerate(self.strips):
            for j in range(len(rz) - 1):
                for i in range(self.n):
                    if skip is not None and skip(k, i, j):
                        continue
                    col = self.color(k, i, j)
                    a, b = self.vertex(k, i, j, col), self.vertex(k, i + 1, j, col)
                    c, d = self.vertex(k, i + 1, j + 1, col), self.vertex(k, i, j + 1, col)
                    if rz[j][0] == 0.0:
                        self.mesh.tri(a, c, d)
                    elif rz[j + 1][0] == 0.0:
                        self.mesh.tri(a, b, c)
                    else:
                        self.mesh.quad(a, b, c, d)


def triangulate_polygon(poly):
    """Ear clipping of a simple 2D polygon; returns index triples."""
    idx = list(range(len(poly)))
    if area2d(poly) < 0.0:
        idx.reverse()
    tris = []
    while len(idx) > 3:
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if tri_area2d(poly[a], poly[b], poly[c]) <= 1e-9:
                continue
            inside = False
            for m in idx:
                if m in (a, b, c):
                    continue
                p = poly[m]
                if (tri_area2d(poly[a], poly[b], p) >= 0 and tri_area2d(poly[b], poly[c], p) >= 0
                        and tri_area2d(poly[c], poly[a], p) >= 0):
                    inside = True
                    break
            if not inside:
                tris.append((a, b, c))
                idx.pop(k)
                break
        else:
            raise ValueError("ear clipping failed")
    tris.append(tuple(idx))
    return tris


def flat_polygon(mesh, pts, normal, col):
    """A planar polygon face with its own vertices (flat normal)."""
    drop = max(range(3), key=lambda k: abs(normal[k]))
    keep = [k for k in range(3) if k != drop]
    poly = [(p[keep[0]], p[keep[1]]) for p in pts]
    ids = [mesh.vert(None, p, normal, col) for p in pts]
    for a, b, c in triangulate_polygon(poly):
        mesh.tri(ids[a], ids[b], ids[c])


def zipper(mesh, inner, outer, centre):
    """Triangulates the ring between two closed loops that are star-shaped about `centre`
    (2D parameter coordinates). Loops are lists of (vertex index, (u, v)). Verifies that the
    triangles tile the ring exactly (same orientation, areas adding up)."""

    def prep(loop):
        if area2d([q for _, q in loop]) < 0.0:
            loop = loop[::-1]
        angs = [math.atan2(q[1] - centre[1], q[0] - centre[0]) % (2.0 * math.pi) for _, q in loop]
        start = min(range(len(loop)), key=lambda k: angs[k])
        out, prev = [], None
        for m in range(len(loop) + 1):
            k = (start + m) % len(loop)
            a = angs[k]
            while prev is not None and a < prev:
                a += 2.0 * math.pi
            out.append((loop[k][0], loop[k][1], a))
            prev = a
        return out

    A, B = prep(inner), prep(outer)
    i = j = 0
    tris = []
    while i < len(A) - 1 or j < len(B) - 1:
        if j == len(B) - 1 or (i < len(A) - 1 and A[i + 1][2] <= B[j + 1][2]):
            tris.append((A[i], B[j], A[i + 1]))
            i += 1
        else:
            tris.append((A[i], B[j], B[j + 1]))
            j += 1
    areas = [tri_area2d(a[1], b[1], c[1]) for a, b, c in tris]
    expected = abs(area2d([q for _, q in outer])) - abs(area2d([q for _, q in inner]))
    if not (all(s < -1e-9 for s in areas) or all(s > 1e-9 for s in areas)) or \
            abs(abs(sum(areas)) - expected) > 1e-6 * expected:
        raise ValueError("%s: zipper triangulation is not a tiling" % mesh.name)
    for a, b, c in tris:
        mesh.tri(a[0], b[0], c[0])


# ----------------------------------------------------------------------------------------------
# objects


def make_can():
    mesh = Mesh("can")
    R, n = 33.0, 64
    metal, dark, lid = rgba(175, 175, 182), rgba(105, 105, 112), rgba(205, 205, 212)
    red, yellow, white = rgba(200, 28, 38), rgba(242, 196, 36), rgba(246, 246, 246)
    stripe = set(range(0, 4))  # angular cells of the marker stripe (22.5 degrees)

    def body_color(i, j):
        if j in (0, 5):
            return metal
        if i in stripe:
            return white
        return yellow if j == 3 else red

    body = [(R, z) for z in (-55.0, -46.0, -10.0, 24.0, 31.0, 44.0, 49.0)]
    strips = [
        (line_pts((0.0, -60.0), (28.0, -60.0), 2), dark),    # bottom
        (line_pts((28.0, -60.0), (R, -55.0), 1), metal),      # bottom chamfer
        (body, body_color),                                   # metal / label / metal
        (line_pts((R, 49.0), (29.5, 56.0), 1), metal),        # neck taper
        (line_pts((29.5, 56.0), (29.5, 60.0), 1), metal),     # neck
        (line_pts((29.5, 60.0), (27.0, 60.0), 1), metal),     # rim top
        (line_pts((27.0, 60.0), (27.0, 57.5), 1), lid),       # lid wall (faces the recess)
        (line_pts((27.0, 57.5), (0.0, 57.5), 2), lid),        # recessed lid
    ]
    Lathe(mesh, "can", n, strips).build()
    return mesh


def subdivide(mesh, levels):
    """Splits every triangle into four, `levels` times, sharing each edge's midpoint between the
    triangles of that edge (so closed surfaces stay closed). Gives flat-faced models enough
    vertices for farthest-point anchors (K up to 256) without changing their shape."""
    for _ in range(levels):
        faces, mesh.faces, mids = mesh.faces, [], {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in mids:
                (pa, na, ca), (pb, nb, cb) = mesh.verts[a], mesh.verts[b]
                pos = tuple(0.5 * (x + y) for x, y in zip(pa, pb))
                col = tuple((x + y) // 2 for x, y in zip(ca, cb))
                mids[key] = mesh.vert(None, pos, add(na, nb), col)
            return mids[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            mesh.faces.extend([(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)])
    return mesh


def make_box():
    mesh = Mesh("box")
    hx, hy, hz = 80.0, 45.0, 25.0
    faces = [  # (normal, colour)
        ((1.0, 0.0, 0.0), rgba(214, 48, 48)),
        ((-1.0, 0.0, 0.0), rgba(40, 190, 200)),
        ((0.0, 1.0, 0.0), rgba(52, 170, 64)),
        ((0.0, -1.0, 0.0), rgba(196, 64, 196)),
        ((0.0, 0.0, 1.0), rgba(50, 78, 214)),
        ((0.0, 0.0, -1.0), rgba(232, 206, 44)),
    ]
    h = (hx, hy, hz)
    for normal, col in faces:
        ax = [k for k in range(3) if normal[k] != 0.0][0]
        u, v = [k for k in range(3) if k != ax]
        pts = []
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [0.0, 0.0, 0.0]
            p[ax] = normal[ax] * h[ax]
            p[u], p[v] = su * h[u], sv * h[v]
            pts.append(tuple(p))
        flat_polygon(mesh, pts, normal, col)
    return subdivide(mesh, 4)


def make_mug():
    mesh = Mesh("mug")
    n = 64
    Ro, Ri = 40.0, 36.5                  # outer / inner wall radius
    zb, zr = -48.0, 46.25                # bottom, start of the rounded rim (top at 48)
    zib, fillet = -41.0, 4.0             # inner bottom, inner fillet radius
    rows = 16                            # rows of the outer wall
    cream, inside, foot = rgba(236, 226, 200), rgba(214, 206, 186), rgba(186, 170, 142)
    band, handle_col = rgba(178, 34, 52), rgba(32, 72, 160)
    band_rows = {14}

    rim_c = (0.5 * (Ro + Ri), zr)
    outer_wall = line_pts((Ro, zb + 2.0), (Ro, zr), rows)
    strips = [
        (line_pts((0.0, zb), (Ro - 2.0, zb), 2), foot),                       # 0 bottom
        (line_pts((Ro - 2.0, zb), (Ro, zb + 2.0), 1), cream),                 # 1 foot chamfer
        (outer_wall, lambda i, j: band if j in band_rows else cream),         # 2 outer wall
        (arc_pts(rim_c, 0.5 * (Ro - Ri), 0.0, 180.0, 6, True), cream),        # 3 rounded rim
        (line_pts((Ri, zr), (Ri, zib + fillet), 1), inside),                  # 4 inner wall
        (arc_pts((Ri - fillet, zib + fillet), fillet, 0.0, -90.0, 4, False), inside),  # 5 fillet
        (line_pts((Ri - fillet, zib), (0.0, zib), 2), inside),                # 6 inner bottom
    ]
    lathe = Lathe(mesh, "mug", n, strips)

    # Handle: a tube of elliptical cross-section (ry across, ru along the bend) on a "D" path in
    # the xz plane: straight out of the wall at z1, a half circle, straight back in at z2.
    z1, z2, a, ry, ru = 26.0, -24.0, 7.0, 7.0, 4.5
    m, K = 16, 20                        # tube segments around, along the half circle
    zc, Rp = 0.5 * (z1 + z2), 0.5 * (z1 - z2)
    Y = (0.0, 1.0, 0.0)
    cphi = [(math.cos(2.0 * math.pi * j / m), math.sin(2.0 * math.pi * j / m)) for j in range(m)]

    def ring(P, U, on_wall):
        pts = []
        for c, s in cphi:
            p = add(add(P, scale(Y, ry * c)), scale(U, ru * s))
            if on_wall:  # the end ring lies on the outer wall cylinder
                p = (math.sqrt(Ro * Ro - p[1] * p[1]), p[1], p[2])
            nrm = normalize(add(scale(Y, c / ry), scale(U, s / ru)))
            pts.append((p, nrm))
        return pts

    up, down = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
    rings = [ring((Ro, 0.0, z1), up, True), ring((Ro + 0.5 * a, 0.0, z1), up, False)]
    for k in range(K + 1):
        b = math.pi * k / K
        P = (Ro + a + Rp * math.sin(b), 0.0, zc + Rp * math.cos(b))
        rings.append(ring(P, (math.sin(b), 0.0, math.cos(b)), False))
    rings += [ring((Ro + 0.5 * a, 0.0, z2), down, False), ring((Ro, 0.0, z2), down, True)]
    ids = [[mesh.vert(("handle", r, j), p, nrm, handle_col) for j, (p, nrm) in enumerate(rg)]
           for r, rg in enumerate(rings)]
    for r in range(len(rings) - 1):
        for j in range(m):
            mesh.quad(ids[r][j], ids[r][(j + 1) % m], ids[r + 1][(j + 1) % m], ids[r + 1][j])

    # Holes in the outer wall where the handle ends: the wall cells around each end are left
    # out of the lathe and the ring between their border and the handle's end ring is zipped.
    zs = [p[1] for p in outer_wall]
    dz_margin, cols = 2.5, int(math.ceil((Ro * math.asin(ry / Ro) + 2.5) / (2.0 * math.pi * Ro / n)))
    windows = []
    for zh, end_ring in ((z1, rings[0]), (z2, rings[-1])):
        j0 = max(j for j in range(rows) if zs[j] <= zh - ru - dz_margin)
        j1 = min(j for j in range(1, rows + 1) if zs[j] >= zh + ru + dz_margin)
        windows.append((zh, j0, j1, end_ring))

    def skip(k, i, j):
        if k != 2:
            return False
        si = i if i < n // 2 else i - n
        return -cols <= si < cols and any(j0 <= j < j1 for _, j0, j1, _ in windows)

    lathe.build(skip)
    s_of = lambda i: Ro * 2.0 * math.pi * i / n
    for zh, j0, j1, end_ring in windows:
        for jj in range(j0, j1):
            if lathe.color(2, 0, jj) != cream:
                raise ValueError("mug: handle window overlaps the band")
        border = [(i, j0) for i in range(-cols, cols + 1)] + \
                 [(cols, jp) for jp in range(j0 + 1, j1 + 1)] + \
                 [(i, j1) for i in range(cols - 1, -cols - 1, -1)] + \
                 [(-cols, jp) for jp in range(j1 - 1, j0, -1)]
        outer = [(lathe.vertex(2, i, jp, cream), (s_of(i), zs[jp])) for i, jp in border]
        inner = []
        for j, (p, _) in enumerate(end_ring):
            v = mesh.vert(("wallhole", zh, j), p, (p[0], p[1], 0.0), cream)
            inner.append((v, (Ro * math.atan2(p[1], p[0]), p[2])))
        zipper(mesh, inner, outer, (0.0, zh))
    return mesh


def make_bracket():
    mesh = Mesh("bracket")
    W = 60.0                                   # extrusion along y: 0 .. W
    # L profile in the xz plane, counter-clockwise; chamfer on the outer top corner of the leg.
    prof = [(0.0, 0.0), (110.0, 0.0), (110.0, 10.0), (12.0, 10.0), (12.0, 80.0), (6.0, 80.0),
            (0.0, 74.0)]
    cols = [rgba(120, 122, 132), rgba(204, 58, 48), None, rgba(74, 112, 182), rgba(58, 168, 88),
            rgba(236, 198, 40), rgba(132, 82, 162)]   # colour of edge k -> k+1 (None: top plate)
    top_col = rgba(84, 124, 194)
    flat_polygon(mesh, [(x, 0.0, z) for x, z in prof], (0.0, -1.0, 0.0), rgba(96, 136, 206))
    flat_polygon(mesh, [(x, W, z) for x, z in prof], (0.0, 1.0, 0.0), rgba(60, 92, 162))
    for k in range(len(prof)):
        (x0, z0), (x1, z1) = prof[k], prof[(k + 1) % len(prof)]
        nrm = normalize((z1 - z0, 0.0, -(x1 - x0)))
        if cols[k] is not None:
            flat_polygon(mesh, [(x0, 0.0, z0), (x1, 0.0, z1), (x1, W, z1), (x0, W, z0)], nrm, cols[k])

    # Boss on the base plate's top face (z = 10), off-centre; its foot ring is the face's hole.
    bx, by, br, zt = 70.0, 20.0, 9.0, 10.0
    nb = 32
    boss = Lathe(mesh, "boss", nb, [
        (line_pts((br, zt), (br, 23.5), 1), rgba(72, 72, 78)),
        (line_pts((br, 23.5), (br - 1.5, 25.0), 1), rgba(150, 150, 158)),
        (line_pts((br - 1.5, 25.0), (0.0, 25.0), 1), rgba(240, 140, 30)),
    ], centre=(bx, by))
    boss.build()
    up = (0.0, 0.0, 1.0)
    hole = []
    for i in range(nb):
        p = boss.pos(br, zt, i)
        hole.append((mesh.vert(("tophole", i), p, up, top_col), (p[0], p[1])))
    # Window square around the hole (sides subdivided) zipped to the hole; the four trapezoids
    # between the window and the face's outer rectangle (corners only) are fanned.
    h, ms = 1.6 * br, 4
    x0, x1, y0, y1 = 12.0, 110.0, 0.0, W
    if not (x0 < bx - h and bx + h < x1 and y0 < by - h and by + h < y1):
        raise ValueError("bracket: boss window leaves the top face")
    wc = [(bx - h, by - h), (bx + h, by - h), (bx + h, by + h), (bx - h, by + h)]
    wpts = []
    for k in range(4):
        (ua, va), (ub, vb) = wc[k], wc[(k + 1) % 4]
        for t in range(ms):
            wpts.append((ua + (ub - ua) * t / ms, va + (vb - va) * t / ms))
    wids = [mesh.vert(None, (u, v, zt), up, top_col) for u, v in wpts]
    zipper(mesh, hole, list(zip(wids, wpts)), (bx, by))
    rc = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    rids = [mesh.vert(None, (u, v, zt), up, top_col) for u, v in rc]
    for k in range(4):
        side = [wids[(k * ms + t) % (4 * ms)] for t in range(ms + 1)]
        for t in range(ms):
            mesh.tri(rids[k], side[t], side[t + 1])
        mesh.tri(rids[k], rids[(k + 1) % 4], side[ms])
    return subdivide(mesh, 2)


def make_pyramid():
    mesh = Mesh("pyramid")
    base = [(-46.0, -30.0, 0.0), (18.0, -40.0, 0.0), (50.0, -4.0, 0.0), (28.0, 36.0, 0.0),
            (-38.0, 30.0, 0.0)]
    apex = (8.0, -4.0, 92.0)
    cols = [rgba(210, 52, 52), rgba(236, 160, 36), rgba(60, 170, 80), rgba(48, 110, 210),
            rgba(150, 70, 180)]
    flat_polygon(mesh, base, (0.0, 0.0, -1.0), rgba(90, 90, 96))
    for k in range(len(base)):
        a, b = base[k], base[(k + 1) % len(base)]
        nrm = normalize(cross(sub(b, a), sub(apex, a)))
        flat_polygon(mesh, [a, b, apex], nrm, cols[k])
    return subdivide(mesh, 4)


OBJECTS = [make_can, make_box, make_mug, make_bracket, make_pyramid]


def rot180(axis):
    d = [1 if k == axis else -1 for k in range(3)]
    return [d[0], 0, 0, 0, 0, d[1], 0, 0, 0, 0, d[2], 0, 0, 0, 0, 1]


SYMMETRIES = {
    "1": {"symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}]},
    "2": {"symmetries_discrete": [rot180(0), rot180(1), rot180(2)]},
}


def symmetries_text():
    lines = ["{"]
    items = sorted(SYMMETRIES.items(), key=lambda kv: int(kv[0]))
    for k, (obj, entry) in enumerate(items):
        parts = []
        for name, value in entry.items():
            inner = (",\n").join("      " + json.dumps(v) for v in value)
            parts.append('    "%s": [\n%s\n    ]' % (name, inner))
        lines.append('  "%s": {\n%s\n  }%s' % (obj, ",\n".join(parts), "," if k + 1 < len(items) else ""))
    lines.append("}")
    text = "\n".join(lines) + "\n"
    if json.loads(text) != SYMMETRIES:
        raise ValueError("symmetries.json does not round-trip")
    return text


def model_name(obj_id):
    return "obj_%06d.ply" % obj_id


def write_all(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    for obj_id, make in enumerate(OBJECTS, start=1):
        mesh = make()
        mesh.centre()
        with open(os.path.join(out_dir, model_name(obj_id)), "w", encoding="ascii", newline="\n") as f:
            f.write(ply_text(mesh))
        print("wrote %s (%s): %d vertices, %d faces" % (model_name(obj_id), mesh.name,
                                                         len(mesh.verts), len(mesh.faces)))
    with open(os.path.join(out_dir, "symmetries.json"), "w", encoding="ascii", newline="\n") as f:
        f.write(symmetries_text())
    print("wrote symmetries.json")


# ----------------------------------------------------------------------------------------------
# independent check of the written files


EXPECTED_HEADER = ["ply", "format ascii 1.0", None, "property float x", "property float y",
                   "property float z", "property float nx", "property float ny", "property float nz",
                   "property uchar red", "property uchar green", "property uchar blue",
                   "property uchar alpha", None, "property list uchar int vertex_indices",
                   "end_header"]


def read_ply(path):
    with open(path, "r", encoding="ascii") as f:
        lines = f.read().split("\n")
    if lines[-1] != "":
        raise ValueError("no final newline")
    head = lines[:16]
    for k, want in enumerate(EXPECTED_HEADER):
        if want is not None and head[k] != want:
            raise ValueError("header line %d: %r" % (k + 1, head[k]))
    wv, nv = head[2].rsplit(" ", 1)
    wf, nf = head[13].rsplit(" ", 1)
    if wv != "element vertex" or wf != "element face":
        raise ValueError("element lines")
    nv, nf = int(nv), int(nf)
    body = lines[16:-1]
    if len(body) != nv + nf:
        raise ValueError("line count")
    keys, pos, nrm, col = [], [], [], []
    for line in body[:nv]:
        t = line.split(" ")
        if len(t) != 10:
            raise ValueError("vertex line %r" % line)
        keys.append(tuple(t[:3]))
        pos.append(tuple(float(x) for x in t[:3]))
        nrm.append(tuple(float(x) for x in t[3:6]))
        c = tuple(int(x) for x in t[6:])
        if any(not 0 <= x <= 255 for x in c) or c[3] != 255:
            raise ValueError("colour %r" % (c,))
        col.append(c[:3])
    faces = []
    for line in body[nv:]:
        t = [int(x) for x in line.split(" ")]
        if len(t) != 4 or t[0] != 3 or any(not 0 <= x < nv for x in t[1:]):
            raise ValueError("face line %r" % line)
        faces.append(tuple(t[1:]))
    return keys, pos, nrm, col, faces


def rotate_points(points, T):
    return [(T[0] * p[0] + T[1] * p[1] + T[2] * p[2] + T[3],
             T[4] * p[0] + T[5] * p[1] + T[6] * p[2] + T[7],
             T[8] * p[0] + T[9] * p[1] + T[10] * p[2] + T[11]) for p in points]


def maps_onto_itself(points, T, tol=2e-3):
    cell = 0.01
    grid = {}
    for p in points:
        grid.setdefault(tuple(int(math.floor(c / cell)) for c in p), []).append(p)
    for q in rotate_points(points, T):
        g = [int(math.floor(c / cell)) for c in q]
        found = False
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for p in grid.get((g[0] + dx, g[1] + dy, g[2] + dz), ()):
                        if abs(p[0] - q[0]) <= tol and abs(p[1] - q[1]) <= tol and abs(p[2] - q[2]) <= tol:
                            found = True
        if not found:
            return False
    return True


def axis_rotation(axis, angle):
    x, y, z = normalize(tuple(axis))
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return [c + x * x * C, x * y * C - z * s, x * z * C + y * s, 0.0,
            y * x * C + z * s, c + y * y * C, y * z * C - x * s, 0.0,
            z * x * C - y * s, z * y * C + x * s, c + z * z * C, 0.0, 0.0, 0.0, 0.0, 1.0]


def check_model(path, sym_entry):
    keys, pos, nrm, col, faces = read_ply(path)
    problems = []
    weld = {}
    wid = [weld.setdefault(k, len(weld)) for k in keys]
    wpos = [None] * len(weld)
    for v, w in enumerate(wid):
        wpos[w] = pos[v]
    # normals
    worst_len = max(abs(norm(n) - 1.0) for n in nrm)
    if worst_len > 1e-5:
        problems.append("normal length off by %.2g" % worst_len)
    # faces: degenerate, orientation against vertex normals
    min_cos, min_area = 2.0, float("inf")
    for a, b, c in faces:
        if len({wid[a], wid[b], wid[c]}) < 3:
            problems.append("face with repeated vertex")
            continue
        fn = cross(sub(pos[b], pos[a]), sub(pos[c], pos[a]))
        min_area = min(min_area, 0.5 * norm(fn))
        vn = add(add(nrm[a], nrm[b]), nrm[c])
        min_cos = min(min_cos, dot(fn, vn) / (norm(fn) * norm(vn)))
    if min_area < 1e-6:
        problems.append("degenerate face (area %.3g)" % min_area)
    if min_cos <= 0.0:
        problems.append("a face normal opposes its vertex normals (cos %.3f)" % min_cos)
    # edges: each undirected edge in exactly two faces, used in opposite directions
    edges = {}
    for a, b, c in faces:
        for u, v in ((wid[a], wid[b]), (wid[b], wid[c]), (wid[c], wid[a])):
            edges.setdefault((min(u, v), max(u, v)), []).append((u, v))
    bad = [e for e, uses in edges.items() if len(uses) != 2 or uses[0] != (uses[1][1], uses[1][0])]
    if bad:
        problems.append("%d edges not shared by exactly two opposite faces" % len(bad))
    # components (faces joined through welded vertices)
    parent = list(range(len(weld)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b, c in faces:
        for u, v in ((wid[a], wid[b]), (wid[a], wid[c])):
            ru, rv = find(u), find(v)
            if ru != rv:
                parent[max(ru, rv)] = min(ru, rv)
    comps = {}
    for a, b, c in faces:
        r = find(wid[a])
        d = comps.setdefault(r, {"F": 0, "vol": 0.0, "V": set()})
        d["F"] += 1
        d["vol"] += dot(pos[a], cross(pos[b], pos[c])) / 6.0
        d["V"].update((wid[a], wid[b], wid[c]))
    comp_desc = []
    for r in sorted(comps):
        d = comps[r]
        E = sum(1 for e in edges if find(e[0]) == r)
        chi = len(d["V"]) - E + d["F"]
        if d["vol"] <= 0.0:
            problems.append("component with volume %.3f" % d["vol"])
        comp_desc.append("volume %.1f cm3, genus %d" % (d["vol"] / 1000.0, (2 - chi) // 2))
    # bounding box
    lo = [min(p[k] for p in pos) for k in range(3)]
    hi = [max(p[k] for p in pos) for k in range(3)]
    off = max(abs(lo[k] + hi[k]) / 2.0 for k in range(3))
    if off > 1e-3:
        problems.append("bounding box centre off the origin by %.4f mm" % off)
    # symmetries: listed ones must hold for the geometry, unlisted 180-degree flips must not
    sym_notes = []
    sym_entry = sym_entry or {}
    for T in sym_entry.get("symmetries_discrete", []):
        if not maps_onto_itself(wpos, T):
            problems.append("listed discrete symmetry %s does not hold" % T)
    for s in sym_entry.get("symmetries_continuous", []):
        ok = all(maps_onto_itself(wpos, axis_rotation(s["axis"], 2.0 * math.pi * k / 64.0))
                 for k in (1, 5, 32))
        if not ok:
            problems.append("listed continuous symmetry %s does not hold" % s)
    cont_axes = [tuple(normalize(tuple(s["axis"]))) for s in sym_entry.get("symmetries_continuous", [])]
    for axis in range(3):
        T = rot180(axis)
        implied = any(abs(a[axis]) > 1.0 - 1e-9 for a in cont_axes)
        if T not in sym_entry.get("symmetries_discrete", []) and not implied and maps_onto_itself(wpos, T):
            problems.append("unlisted symmetry: 180 deg about %s" % "xyz"[axis])
    n_sym = len(sym_entry.get("symmetries_discrete", [])) + len(sym_entry.get("symmetries_continuous", []))
    summary = ("%d vertices, %d faces, size %.1f x %.1f x %.1f mm, %d colours, %d component(s): %s, "
               "%d symmetry entr%s verified" % (
                   len(pos), len(faces), hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], len(set(col)),
                   len(comps), "; ".join(comp_desc), n_sym, "y" if n_sym == 1 else "ies"))
    return problems, summary


def check_all(out_dir):
    with open(os.path.join(out_dir, "symmetries.json"), encoding="ascii") as f:
        syms = json.load(f)
    ok = True
    for obj_id in range(1, len(OBJECTS) + 1):
        path = os.path.join(out_dir, model_name(obj_id))
        try:
            problems, summary = check_model(path, syms.get(str(obj_id)))
        except (OSError, ValueError) as e:
            problems, summary = [str(e)], ""
        status = "ok" if not problems else "FAILED: " + "; ".join(problems)
        print("check %s: %s %s" % (model_name(obj_id), status, summary))
        ok = ok and not problems
    extra = set(syms) - {str(k) for k in range(1, len(OBJECTS) + 1)}
    if extra:
        print("check symmetries.json: FAILED: unknown object ids %s" % sorted(extra))
        ok = False
    print("check: %s" % ("all models passed" if ok else "FAILED"))
    return ok


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(here, "..", "assets"),
                        help="output folder (default: assets/ of the repository)")
    parser.add_argument("--check", action="store_true", help="check the files after writing them")
    parser.add_argument("--check-only", action="store_true", help="only check the files in --out")
    args = parser.parse_args()
    out_dir = os.path.normpath(args.out)
    if not args.check_only:
        write_all(out_dir)
    if args.check or args.check_only:
        return 0 if check_all(out_dir) else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
