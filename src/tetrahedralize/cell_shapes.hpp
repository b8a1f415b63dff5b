#pragma once
// The per-type tables of the tetrahedralisation: for every 3D cell type,
// which of its points are the corners of its linear shape, and that
// shape's faces (local corner numbers, VTK's order). A new cell type is
// one more row here. Higher-order cells (quadratic, Lagrange, Bezier) list
// their corners first, so they are split by those.
#include <cstdint>

#include "tetcast/cells.hpp"

namespace tetcast::split {

inline constexpr int kMaxFaces = 8;
inline constexpr int kMaxFacePoints = 6;

struct Face {
  int8_t count;
  int8_t corner[kMaxFacePoints];
};

struct Shape {
  int8_t corners;          // points of the linear shape
  int8_t faces;            // number of faces
  Face face[kMaxFaces];    // outward order
  int8_t corner_of[12];    // shape corner k is cell point corner_of[k]
};

inline constexpr Shape kTetShape = {4, 4, {{3, {0, 1, 3}}, {3, {1, 2, 3}}, {3, {2, 0, 3}}, {3, {0, 2, 1}}},
                                    {0, 1, 2, 3}};
inline constexpr Shape kHexShape = {8, 6,
                                    {{4, {0, 3, 2, 1}}, {4, {4, 5, 6, 7}}, {4, {0, 1, 5, 4}},
                                     {4, {1, 2, 6, 5}}, {4, {2, 3, 7, 6}}, {4, {3, 0, 4, 7}}},
                                    {0, 1, 2, 3, 4, 5, 6, 7}};
// A voxel's points are in x, y, z bit order; as a hexahedron they go round.
inline constexpr Shape kVoxelShape = {8, 6,
                                      {{4, {0, 3, 2, 1}}, {4, {4, 5, 6, 7}}, {4, {0, 1, 5, 4}},
                                       {4, {1, 2, 6, 5}}, {4, {2, 3, 7, 6}}, {4, {3, 0, 4, 7}}},
                                      {0, 1, 3, 2, 4, 5, 7, 6}};
inline constexpr Shape kWedgeShape = {6, 5,
                                      {{3, {0, 1, 2}}, {3, {3, 5, 4}}, {4, {0, 3, 4, 1}},
                                       {4, {1, 4, 5, 2}}, {4, {2, 5, 3, 0}}},
                                      {0, 1, 2, 3, 4, 5}};
inline constexpr Shape kPyramidShape = {5, 5,
                                        {{4, {0, 3, 2, 1}}, {3, {0, 1, 4}}, {3, {1, 2, 4}},
                                         {3, {2, 3, 4}}, {3, {3, 0, 4}}},
                                        {0, 1, 2, 3, 4}};
inline constexpr Shape kPentagonalPrismShape = {
    10, 7,
    {{5, {0, 4, 3, 2, 1}}, {5, {5, 6, 7, 8, 9}}, {4, {0, 1, 6, 5}}, {4, {1, 2, 7, 6}},
     {4, {2, 3, 8, 7}}, {4, {3, 4, 9, 8}}, {4, {4, 0, 5, 9}}},
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}};
inline constexpr Shape kHexagonalPrismShape = {
    12, 8,
    {{6, {0, 5, 4, 3, 2, 1}}, {6, {6, 7, 8, 9, 10, 11}}, {4, {0, 1, 7, 6}}, {4, {1, 2, 8, 7}},
     {4, {2, 3, 9, 8}}, {4, {3, 4, 10, 9}}, {4, {4, 5, 11, 10}}, {4, {5, 0, 6, 11}}},
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}};

// The shape of a 3D cell type, or null (polyhedra, convex point sets and
// lower dimensions are not in the table). `higher_order` says the type has
// more points than corners.
inline const Shape* shape_of(int type, bool* higher_order = nullptr) {
  bool ho = true;
  const Shape* s = nullptr;
  switch (type) {
    case kTetra: ho = false; [[fallthrough]];
    case kQuadraticTetra: case kLagrangeTetrahedron: case kBezierTetrahedron:
      s = &kTetShape; break;
    case kVoxel: ho = false; s = &kVoxelShape; break;
    case kHexahedron: ho = false; [[fallthrough]];
    case kQuadraticHexahedron: case kTriquadraticHexahedron: case kBiquadraticQuadraticHexahedron:
    case kLagrangeHexahedron: case kBezierHexahedron:
      s = &kHexShape; break;
    case kWedge: ho = false; [[fallthrough]];
    case kQuadraticWedge: case kQuadraticLinearWedge: case kBiquadraticQuadraticWedge:
    case kLagrangeWedge: case kBezierWedge:
      s = &kWedgeShape; break;
    case kPyramid: ho = false; [[fallthrough]];
    case kQuadraticPyramid: case kTriquadraticPyramid: case kLagrangePyramid: case kBezierPyramid:
      s = &kPyramidShape; break;
    case kPentagonalPrism: ho = false; s = &kPentagonalPrismShape; break;
    case kHexagonalPrism: ho = false; s = &kHexagonalPrismShape; break;
    default: return nullptr;
  }
  if (higher_order) *higher_order = ho;
  return s;
}

}  // namespace tetcast::split
