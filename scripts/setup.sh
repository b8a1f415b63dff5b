#!/usr/bin/env bash
# Installs what tetcast needs on Debian 12 and builds it in build/ (Release).
# Safe to run again: apt is skipped when every package is already there,
# and CMake rebuilds only what changed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Debian 12's OpenImageIO CMake package refers to files of two packages that
# libopenimageio-dev does not pull in: its command-line tools (imported
# targets, openimageio-tools) and /usr/include/opencv4 (an include
# directory, libopencv-core-dev). find_package(OpenImageIO) fails without them.
packages=(
  build-essential cmake pkg-config
  libembree-dev libglm-dev libopenimageio-dev openimageio-tools libopencv-core-dev
  libbenchmark-dev libgtest-dev libtbb-dev libcli11-dev
  # readers: XML, the decompressors, JSON, base64, Exodus II (netCDF)
  libpugixml-dev zlib1g-dev libdeflate-dev liblz4-dev liblzma-dev nlohmann-json3-dev libb64-dev
  libexodusii-dev libnetcdf-dev
  # tests: files written by other programs (VTK through ParaView's Python,
  # meshio (its Exodus II reader needs netCDF4), Gmsh, TetGen)
  paraview python3-paraview python3-meshio python3-netcdf4 python3-numpy python3-pytest gmsh tetgen
  # VTK's renderer beside tetcast's, off screen (xvfb-run needs xauth)
  xvfb xauth libgl1-mesa-dri
  # vtk/ and paraview/: the VTK module and the ParaView plug-in build against
  # ParaView's bundled VTK (paraview-dev), whose CMake package also wants
  # MPI's C headers (its VTK::mpi), GLEW's (VTK::glew) and FreeType's
  # (VTK::freetype); the plug-in's
  # parallel test runs mpirun -np 2 pvbatch
  paraview-dev libopenmpi-dev libfreetype-dev openmpi-bin libglew-dev
  # the Python module (pybind11, for Debian's /usr/bin/python3) and its docs example
  pybind11-dev python3-dev python3-matplotlib
  # sanitizers and fuzzing
  clang libclang-rt-dev
)

# Installed for this machine's architecture (or for all): a package also
# installed for another one (arm64, by check.sh arm64) has one status line
# per architecture.
native=$(dpkg --print-architecture)
missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status} ${Architecture}\n' "$p" 2>/dev/null || true)
  grep -qxE "install ok installed ($native|all)" <<<"$status" || missing+=("$p")
done

if ((${#missing[@]})); then
  if ((EUID != 0)); then
    echo "setup.sh: missing packages: ${missing[*]}; run this script as root to install them" >&2
    exit 1
  fi
  echo "setup.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
