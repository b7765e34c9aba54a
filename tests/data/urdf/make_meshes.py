#!/usr/bin/env python3
"""Writes the STL meshes of panda_meshes.urdf (tests/urdf.rs): tessellated cylinders of the two
cylinders of api/examples/arms/panda.urdf that panda_meshes.urdf gives as meshes, each along its
own z, centred at the origin (the <collision> origin places it, as it does the cylinder).

- meshes/link2.stl: binary, in millimetres (the URDF scales it by 0.001), with an 80-byte header
  that starts with "solid" as CAD exporters write it;
- meshes/link4.stl: ASCII, in metres.

Run from this folder: python3 make_meshes.py
"""
import math
import struct

SIDES = 24


def cylinder(radius, length):
    """Triangles of a closed cylinder: SIDES quads on the side, two fans for the faces."""
    half = length / 2
    ring = [
        (radius * math.cos(2 * math.pi * k / SIDES), radius * math.sin(2 * math.pi * k / SIDES))
        for k in range(SIDES)
    ]
    triangles = []
    for k in range(SIDES):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % SIDES]
        triangles.append(((x0, y0, -half), (x1, y1, -half), (x1, y1, half)))
        triangles.append(((x0, y0, -half), (x1, y1, half), (x0, y0, half)))
        triangles.append(((0, 0, half), (x0, y0, half), (x1, y1, half)))
        triangles.append(((0, 0, -half), (x1, y1, -half), (x0, y0, -half)))
    return triangles


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    u, v = (bx - ax, by - ay, bz - az), (cx - ax, cy - ay, cz - az)
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    norm = math.sqrt(sum(c * c for c in n)) or 1.0
    return tuple(c / norm for c in n)


def write_binary(path, triangles, scale):
    header = b"solid link2 (binary, millimetres)".ljust(80, b" ")
    with open(path, "wb") as f:
        f.write(header)
        f.write(struct.pack("<I", len(triangles)))
        for t in triangles:
            f.write(struct.pack("<3f", *normal(t)))
            for v in t:
                f.write(struct.pack("<3f", *(c * scale for c in v)))
            f.write(b"\0\0")


def write_ascii(path, triangles):
    with open(path, "w") as f:
        f.write("solid link4\n")
        for t in triangles:
            f.write("  facet normal %.9g %.9g %.9g\n    outer loop\n" % normal(t))
            for v in t:
                f.write("      vertex %.9g %.9g %.9g\n" % v)
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid link4\n")


write_binary("meshes/link2.stl", cylinder(0.07, 0.316), 1000.0)
write_ascii("meshes/link4.stl", cylinder(0.07, 0.39276233271534583))
