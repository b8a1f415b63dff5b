#pragma once
// How Prep.I's tables name faces and links: connectivity writes them, the
// walks and the packet kernels read them, so both sides of the kernel
// interface take the one definition here.
#include <cstdint>

namespace tetcast {

// Face f of a tet is the triangle opposite its vertex f; its vertices in
// outward order (the right-hand normal points out of a positively
// oriented tet).
inline constexpr int kFaceVertices[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

// A face handle packs a tet and one of its faces: 4 * tet + face, in 32
// bits. All ones is no face (a boundary face's neighbour): with at most
// kMaxTets = 2^30 - 1 tets every handle stays below it.
inline constexpr uint32_t kNoNeighbor = 0xFFFFFFFFu;
inline constexpr uint32_t kMaxTets = (uint32_t(1) << 30) - 1;
inline constexpr uint32_t kHandleTetMask = 0x3FFFFFFFu;  // of handle >> 2
inline uint32_t face_handle(uint32_t tet, int face) { return 4 * tet + uint32_t(face); }
inline uint32_t handle_tet(uint32_t handle) { return handle >> 2; }
inline int handle_face(uint32_t handle) { return int(handle & 3); }

// The second half of a link (Connectivity::links): the other tet's point
// off the shared triangle in the low kPointBits bits, and in the top two
// the rotation r with which that tet lists the triangle (kNoRotation: the
// orders do not match).
inline constexpr int kPointBits = 30;
inline constexpr uint32_t kMaxPoints = uint32_t(1) << kPointBits;
inline constexpr uint32_t kLinkPointMask = kMaxPoints - 1;
inline constexpr uint32_t kNoRotation = 3;
inline uint32_t link_point(uint32_t second_half) { return second_half & kLinkPointMask; }
inline uint32_t link_rotation(uint32_t second_half) { return second_half >> kPointBits; }

}  // namespace tetcast
