# Writes OUT.vtu: the tets of an N^3-cell grid, 6 a hex along its main
# diagonal (conforming, so the mesh is one piece), as ParaView saves an
# unstructured grid: raw appended data, UInt64 block headers, Int64
# connectivity and offsets, Float32 points and a Float32 point array "f".
# The big unstructured mesh of docs/performance.md. numpy only; the
# connectivity is written a slab of cells at a time, so memory stays small.
# Usage:
#   /usr/bin/python3 scripts/make_vtu_tets.py 256 /tmp/t100.vtu   (100 M tets)
import sys

import numpy as np

n = int(sys.argv[1])
out = sys.argv[2]
p = n + 1
points, cells = p ** 3, 6 * n ** 3

# The 6 tets of the unit cube from corner 000 to 111: one per order of
# the axes, each a path along the cube's edges (corner bits x=1, y=2, z=4).
paths = []
for a, b, c in ((1, 2, 4), (1, 4, 2), (2, 1, 4), (2, 4, 1), (4, 1, 2), (4, 2, 1)):
    paths.append((0, a, a | b, a | b | c))
# A corner's offset in point indices.
step = {0: 0}
for bits in range(1, 8):
    step[bits] = (bits & 1) + ((bits >> 1) & 1) * p + ((bits >> 2) & 1) * p * p
tet_offsets = np.array([[step[v] for v in t] for t in paths], dtype=np.int64)  # 6 x 4


def slab(k):
    """The connectivity of the cells of layer k, (n*n*6*4,) Int64."""
    j, i = np.meshgrid(np.arange(n, dtype=np.int64), np.arange(n, dtype=np.int64), indexing="ij")
    base = (i + p * j + p * p * k).reshape(-1, 1, 1)
    return (base + tet_offsets[None, :, :]).reshape(-1)


g = np.linspace(0.0, 1.0, p, dtype=np.float32)
z, y, x = np.meshgrid(g, g, g, indexing="ij")  # x fastest
xyz = np.stack([x + 0.02 * np.sin(6 * y), y + 0.02 * np.sin(5 * z), z + 0.02 * np.sin(4 * x)], axis=-1)
f = (1 + 0.5 * np.sin(3 * x) * np.cos(4 * y) * np.sin(2 * z + 1)).astype(np.float32)

sizes = [points * 4, points * 12, cells * 4 * 8, cells * 8, cells]
offsets = np.cumsum([0] + [8 + s for s in sizes[:-1]])
header = f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="{points}" NumberOfCells="{cells}">
      <PointData Scalars="f">
        <DataArray type="Float32" Name="f" format="appended" offset="{offsets[0]}"/>
      </PointData>
      <Points>
        <DataArray type="Float32" Name="Points" NumberOfComponents="3" format="appended" offset="{offsets[1]}"/>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="appended" offset="{offsets[2]}"/>
        <DataArray type="Int64" Name="offsets" format="appended" offset="{offsets[3]}"/>
        <DataArray type="UInt8" Name="types" format="appended" offset="{offsets[4]}"/>
      </Cells>
    </Piece>
  </UnstructuredGrid>
  <AppendedData encoding="raw">
   _"""
with open(out, "wb") as o:
    o.write(header.encode())

    def block(nbytes):
        o.write(np.uint64(nbytes).tobytes())

    block(sizes[0]); o.write(f.reshape(-1).tobytes())
    block(sizes[1]); o.write(xyz.reshape(-1).tobytes())
    del xyz, f, x, y, z
    block(sizes[2])
    for k in range(n):
        o.write(slab(k).tobytes())
    block(sizes[3])
    chunk = 6 * n * n
    for k in range(n):
        o.write(np.arange(4 * (k * chunk + 1), 4 * ((k + 1) * chunk + 1), 4, dtype=np.int64).tobytes())
    block(sizes[4])
    for k in range(n):
        o.write(np.full(chunk, 10, dtype=np.uint8).tobytes())  # VTK_TETRA
    o.write(b"\n  </AppendedData>\n</VTKFile>\n")
print(f"{out}: {points} points, {cells} tets")
