# vtkTetcastVolumeMapper. The conversion of a vtkDataSet into tetcast's
# CellMesh is a private part of the module (not wrapped).
vtk_module_add_module(Tetcast::VolumeMapper
  CLASSES vtkTetcastVolumeMapper
  SOURCES vtk_to_cells.cpp
  PRIVATE_HEADERS vtk_to_cells.hpp)
vtk_module_link(Tetcast::VolumeMapper PRIVATE tetcast::tetcast)
# The library is built with -ffp-contract=off for its edge tests; nothing
# here inlines them, so the module needs no particular flags.
