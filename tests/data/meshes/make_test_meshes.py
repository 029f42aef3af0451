#!/usr/bin/env python3
"""Writes the small mesh files used by tests/geometry/test_mesh_import.cpp.

Run from anywhere: python3 make_test_meshes.py  (writes next to this script).
The output is deterministic; the files are committed so that the tests do
not depend on this script or on seeddem's own writer. Units: mm.

Good files: the same box (x 10..30, y -5..15, z 0..12.5 mm, 12 triangles,
outward winding; all coordinates exact in float32) as ASCII STL, binary STL,
binary STL whose header starts with "solid", OBJ (triangles), OBJ (quads),
ASCII PLY and binary PLY.
Malformed files: see MALFORMED below; each must raise dem::InputError.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

V = [(x, y, z) for z in (0.0, 12.5) for y in (-5.0, 15.0) for x in (10.0, 30.0)]  # index = x + 2y + 4z
QUADS = [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]  # outward CCW
TRIS = [t for a, b, c, d in QUADS for t in ((a, b, c), (a, c, d))]


def normal(t):
    a, b, c = (V[i] for i in t)
    u = [b[k] - a[k] for k in range(3)]
    w = [c[k] - a[k] for k in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    l = sum(x * x for x in n) ** 0.5
    return tuple(x / l for x in n)


def path(name):
    return os.path.join(HERE, name)


def fnum(x):
    return repr(float(x))


def write_ascii_stl(name, tris, verts=V, truncate_at=None):
    lines = ["solid box"]
    for t in tris:
        n = normal(t) if verts is V else (0.0, 0.0, 1.0)
        lines.append("  facet normal %s %s %s" % tuple(fnum(x) for x in n))
        lines.append("    outer loop")
        for i in t:
            lines.append("      vertex %s %s %s" % tuple(fnum(x) for x in verts[i]))
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid box")
    text = "\n".join(lines) + "\n"
    if truncate_at is not None:
        text = text[:truncate_at]
    with open(path(name), "w") as f:
        f.write(text)


def stl_bytes(tris, verts=V, header=b"seeddem test box, mm", count=None):
    out = bytearray(header.ljust(80, b" ")[:80])
    out += struct.pack("<I", len(tris) if count is None else count)
    for t in tris:
        n = normal(t) if all(isinstance(i, int) for i in t) and verts is V else (0.0, 0.0, 0.0)
        out += struct.pack("<3f", *n)
        for i in t:
            out += struct.pack("<3f", *verts[i])
        out += b"\0\0"
    return bytes(out)


def write(name, data):
    mode = "wb" if isinstance(data, (bytes, bytearray)) else "w"
    with open(path(name), mode) as f:
        f.write(data)


def obj_text(faces, verts=V):
    lines = ["# seeddem test box, mm", "o box"]
    lines += ["v %s %s %s" % tuple(fnum(x) for x in v) for v in verts]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def ply_header(fmt, nv, nf):
    return ("ply\nformat %s 1.0\ncomment seeddem test box, mm\nelement vertex %d\n"
            "property float x\nproperty float y\nproperty float z\nelement face %d\n"
            "property list uchar int vertex_indices\nend_header\n" % (fmt, nv, nf))


def ply_ascii(faces, verts=V, nv=None):
    body = "".join("%s %s %s\n" % tuple(fnum(x) for x in v) for v in verts)
    body += "".join("%d %s\n" % (len(f), " ".join(str(i) for i in f)) for f in faces)
    return ply_header("ascii", len(verts) if nv is None else nv, len(faces)) + body


def ply_binary(faces, verts=V, nv=None):
    body = b"".join(struct.pack("<3f", *v) for v in verts)
    body += b"".join(struct.pack("<B%di" % len(f), len(f), *f) for f in faces)
    return ply_header("binary_little_endian", len(verts) if nv is None else nv, len(faces)).encode() + body


def main():
    # ---- good files: the same box in every format
    write_ascii_stl("box_ascii.stl", TRIS)
    write("box_binary.stl", stl_bytes(TRIS))
    write("box_solid_header.stl", stl_bytes(TRIS, header=b"solid but actually binary"))
    write("box.obj", obj_text(TRIS))
    write("box_quads.obj", obj_text(QUADS))
    write("box.ply", ply_ascii(TRIS))
    write("box_binary.ply", ply_binary(TRIS))

    # ---- files that import with warnings
    # 12 box triangles + a zero-area one (three collinear points) + a duplicate + a reversed duplicate.
    Vd = V + [(10.0, -5.0, 0.0), (20.0, -5.0, 0.0), (30.0, -5.0, 0.0)]
    write("box_degenerate_duplicate.stl", stl_bytes(TRIS + [(8, 9, 10), TRIS[0], TRIS[1][::-1]], verts=Vd))
    # Box without its top face (last two triangles): 4 open edges.
    write("box_open_top.stl", stl_bytes(TRIS[:-2]))

    # ---- malformed files
    write("empty.stl", b"")
    good = stl_bytes(TRIS)
    write("truncated_binary.stl", good[:84 + 50 * 5 + 17])            # count 12, 5.3 records
    write("huge_count.stl", stl_bytes(TRIS[:1], count=4_000_000_000))  # count far above the size
    write("short_binary.stl", good[:40])                               # shorter than the header
    Vn = [(float("nan"), 0.0, 0.0)] + V[1:]
    write("nan_vertex.stl", stl_bytes(TRIS, verts=Vn))
    write_ascii_stl("ascii_truncated.stl", TRIS, truncate_at=400)
    write("ascii_nan.stl", open(path("box_ascii.stl")).read().replace("vertex 10.0 -5.0 0.0", "vertex nan -5.0 0.0", 1))
    x = 12345
    garbage = bytearray()
    for _ in range(1000):
        x = (1103515245 * x + 12345) % 2**31
        garbage.append(x >> 23)
    write("garbage.stl", bytes(garbage))
    write("solid_garbage.stl", b"solid x\n" + bytes(garbage[:300]))
    write("empty_solid.stl", "solid empty\nendsolid empty\n")
    write("nan_vertex.obj", obj_text(TRIS, verts=[(float("nan"), 0.0, 0.0)] + V[1:]))
    write("bad_index.obj", obj_text(TRIS + [(0, 1, 98)]))
    write("lines_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n")
    write("huge_count.ply", ply_ascii(TRIS, nv=2_000_000_000))
    write("huge_count_binary.ply", ply_binary(TRIS, nv=2_000_000_000))
    write("bad_index.ply", ply_ascii(TRIS + [(0, 1, 7000)]))
    write("negative_index.ply", ply_ascii(TRIS + [(0, 1, -5)]))
    write("no_end_header.ply", ply_header("ascii", 8, 12).replace("end_header\n", ""))
    write("truncated_binary.ply", ply_binary(TRIS)[:200])
    # Box of 200 m written in mm (200000 mm): refused with the default scale 1e-3 (> 100 m).
    write("huge_extent.stl", stl_bytes(TRIS, verts=[tuple(c * 1e4 for c in v) for v in V]))
    # Box of 0.006 mm: 6e-6 m with scale 1e-3, below the 1e-5 m limit.
    write("tiny_extent.stl", stl_bytes(TRIS, verts=[tuple(c * 2**-12 for c in v) for v in V]))
    write("box.xyz", "10 -5 0\n")


if __name__ == "__main__":
    main()
