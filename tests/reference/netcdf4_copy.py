"""Copies a netCDF file into the netCDF-4 (HDF5) container, dimensions,
attributes and variables as they are, for tests/test_exodus_reader.cpp.
Usage: netcdf4_copy.py SOURCE DESTINATION"""
import sys

import netCDF4

with netCDF4.Dataset(sys.argv[1]) as src, netCDF4.Dataset(sys.argv[2], "w", format="NETCDF4_CLASSIC") as dst:
    for name in src.ncattrs():
        dst.setncattr(name, src.getncattr(name))
    for name, dim in src.dimensions.items():
        dst.createDimension(name, None if dim.isunlimited() else len(dim))
    for name, var in src.variables.items():
        out = dst.createVariable(name, var.datatype, var.dimensions)
        for a in var.ncattrs():
            if a != "_FillValue":
                out.setncattr(a, var.getncattr(a))
        var.set_auto_mask(False)
        out.set_auto_mask(False)
        out[:] = var[:]
