"""Prints what VTK's vtkExodusIIReader makes of an Exodus II file, as JSON,
for tests/test_exodus_reader.cpp: per element block, in file order, the
VTK cell type, the cell count and the coordinates of the first cell's
points in VTK's order (the reader's own node reordering for higher-order
cells). Usage: exodus_vtk_reader.py FILE"""
import json
import sys

from vtkmodules.vtkIOExodus import vtkExodusIIReader

reader = vtkExodusIIReader()
reader.SetFileName(sys.argv[1])
reader.UpdateInformation()
reader.Update()
output = reader.GetOutput()
blocks = output.GetBlock(0)  # the element blocks
out = []
for b in range(blocks.GetNumberOfBlocks()):
    grid = blocks.GetBlock(b)
    if grid is None or grid.GetNumberOfCells() == 0:
        out.append(None)
        continue
    cell = grid.GetCell(0)
    ids = cell.GetPointIds()
    out.append({
        "type": int(grid.GetCellType(0)),
        "count": int(grid.GetNumberOfCells()),
        "first": [list(grid.GetPoint(ids.GetId(k))) for k in range(ids.GetNumberOfIds())],
    })
print(json.dumps(out))
