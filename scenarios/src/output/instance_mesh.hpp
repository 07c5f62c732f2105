#pragma once
// The surface of an instance (footage_labels.hpp) as a triangle mesh in its own frame, for BOP's object
// models (models/obj_ID.ply), which the pose-error metrics (VSD, MSSD, MSPD) read.
#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "footage_labels.hpp"

namespace twinrig::scenarios {

struct TriangleMesh {
  std::vector<std::array<float, 3>> vertices;       ///< mm, in the instance's frame
  std::vector<std::array<float, 3>> normals;        ///< unit, outward, per vertex
  std::vector<std::array<std::uint8_t, 3>> colours;  ///< the geom's rgba as 8-bit RGB, per vertex
  std::vector<std::array<std::int32_t, 3>> faces;   ///< counter-clockwise seen from outside
};

/// The instance's geoms tessellated (spheres, ellipsoids, capsules and cylinders with 48 slices; boxes and
/// finite planes exactly; mesh geoms as compiled) in its frame: a world geom's own, or its body's. Infinite
/// planes (size 0) and height fields have no surface here. Empty when none of its geoms has one.
TriangleMesh instance_mesh(const mjModel& m, const Instances::Entry& instance);

/// BOP's file name of an object model: obj_000003.ply for obj_id 3.
std::string bop_model_file(int obj_id);

/// The mesh as a binary little-endian PLY (x y z nx ny nz red green blue; faces as vertex_indices).
std::string ply_bytes(const TriangleMesh& mesh);

}  // namespace twinrig::scenarios
