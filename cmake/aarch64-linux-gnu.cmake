# Cross build for arm64 Linux with Debian's g++-aarch64-linux-gnu and the
# arm64 libraries installed through multiarch (/usr/lib/aarch64-linux-gnu);
# the programs run under qemu-aarch64 (scripts/check.sh arm64).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static)
# Libraries and packages of the target only; programs (and header-only
# packages, which are the same for every architecture) from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
