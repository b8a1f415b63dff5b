#pragma once
// Which kernels a frame runs: the options' instruction set, checked
// against this CPU and the mesh's size.
#include "scene/prepared_mesh.hpp"
#include "simd/packet_kernels.hpp"
#include "tetcast/render.hpp"

namespace tetcast {

// The kernels to use, or null for the scalar path. The packet walk's
// gathers take 32-bit signed indices, so larger meshes use the scalar path
// (or, for an instruction set named explicitly, throw Error).
const simd::PacketKernels* packet_kernels_for(Isa isa, const PreparedMesh& mesh);

}  // namespace tetcast
