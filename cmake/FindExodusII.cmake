# Finds the Exodus II C library (Debian's libexodusii-dev: exodusII.h and
# libexoIIv2c) and the netCDF library it reads files through; neither
# ships a CMake package. Defines the imported targets ExodusII::netCDF and
# ExodusII::ExodusII (which links ExodusII::netCDF). Installed beside
# tetcastConfig.cmake, because the static tetcast library needs both.
find_path(ExodusII_INCLUDE_DIR exodusII.h)
find_library(ExodusII_LIBRARY NAMES exodus exoIIv2c)
find_path(ExodusII_NETCDF_INCLUDE_DIR netcdf.h)
find_library(ExodusII_NETCDF_LIBRARY NAMES netcdf)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(ExodusII
  REQUIRED_VARS ExodusII_LIBRARY ExodusII_INCLUDE_DIR ExodusII_NETCDF_LIBRARY ExodusII_NETCDF_INCLUDE_DIR)
if(ExodusII_FOUND AND NOT TARGET ExodusII::ExodusII)
  add_library(ExodusII::netCDF UNKNOWN IMPORTED)
  set_target_properties(ExodusII::netCDF PROPERTIES
    IMPORTED_LOCATION ${ExodusII_NETCDF_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${ExodusII_NETCDF_INCLUDE_DIR})
  add_library(ExodusII::ExodusII UNKNOWN IMPORTED)
  set_target_properties(ExodusII::ExodusII PROPERTIES
    IMPORTED_LOCATION ${ExodusII_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${ExodusII_INCLUDE_DIR}
    INTERFACE_LINK_LIBRARIES ExodusII::netCDF)
endif()
mark_as_advanced(ExodusII_INCLUDE_DIR ExodusII_LIBRARY ExodusII_NETCDF_INCLUDE_DIR ExodusII_NETCDF_LIBRARY)
