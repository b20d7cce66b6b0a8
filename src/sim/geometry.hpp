#pragma once
// The tank as geometry: a union of closed convex pieces (plate slabs, profile boxes, bracket prisms)
// plus loose triangles from meshes. Each piece is closed (every edge is shared by two of its faces,
// with opposite orientation, faces wound counter-clockwise seen from outside), so the union is
// watertight wherever the plates meet: the slabs overlap at every joint instead of abutting, and
// openings are real holes cut out of the slabs (with triangular-fan fillets for rounded corners).
//
// The same description feeds the ray caster (triangles), collision checks (convex pieces), the
// ground-truth surface samples (faces) and the pictures (footprints).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

enum class PieceKind : std::uint8_t { kBox, kPrism, kTriangle };

struct Piece {
  PieceKind kind = PieceKind::kBox;
  Label label = Label::kPlate;
  bool floor = false;  ///< a floor plate (excluded from V_C unless inspect_floor)
  std::uint32_t first_vertex = 0;
  std::uint32_t vertex_count = 0;
  std::uint32_t first_face = 0;
  std::uint32_t face_count = 0;
  Aabb bounds;
};

/// A planar convex polygon of a piece (3 or 4 vertices), counter-clockwise seen from outside.
struct Face {
  std::uint32_t piece = 0;
  std::uint8_t count = 0;
  std::array<std::uint32_t, 4> v{};                  ///< indices into WorldGeometry::vertices
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< outward unit normal
  bool two_sided = false;                            ///< mesh triangles: orientation unknown
};

class WorldGeometry {
 public:
  /// Adds a closed box. Degenerate boxes (an extent below 1e-6 m) are ignored.
  void add_box(const Aabb& box, Label label, bool floor = false);
  /// Adds the prism swept by triangle (a, b, c) along `extrusion`.
  void add_prism(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 const Eigen::Vector3d& extrusion, Label label);
  /// Adds one loose (two-sided) triangle, e.g. from a mesh.
  void add_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, Label label);

  [[nodiscard]] const std::vector<Piece>& pieces() const { return pieces_; }
  [[nodiscard]] const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  [[nodiscard]] const std::vector<Face>& faces() const { return faces_; }
  /// The faces as triangles (fans), indices into vertices(); triangle_face()[i] is its face.
  [[nodiscard]] const std::vector<std::array<std::uint32_t, 3>>& triangles() const { return triangles_; }
  [[nodiscard]] const std::vector<std::uint32_t>& triangle_face() const { return triangle_face_; }
  [[nodiscard]] Label triangle_label(std::uint32_t triangle) const {
    return pieces_[faces_[triangle_face_[triangle]].piece].label;
  }
  [[nodiscard]] Aabb bounds() const;
  /// Total area of the faces with this label, m² (overlaps between pieces counted twice).
  [[nodiscard]] double face_area(Label label) const;
  /// A content hash of everything above (cache keys, determinism checks).
  [[nodiscard]] std::uint64_t hash() const;

 private:
  void add_piece(PieceKind kind, Label label, bool floor, const std::vector<Eigen::Vector3d>& vertices,
                 const std::vector<std::vector<std::uint32_t>>& faces, bool two_sided);

  std::vector<Piece> pieces_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Face> faces_;
  std::vector<std::array<std::uint32_t, 3>> triangles_;
  std::vector<std::uint32_t> triangle_face_;
};

/// `box` minus `cut`: up to six disjoint boxes covering exactly the difference.
std::vector<Aabb> subtract_box(const Aabb& box, const Aabb& cut);

/// Builds the scenario's world: generated plates, openings and structure (from the scenario seed),
/// and the meshes. Errors name the mesh file that could not be read.
Result<WorldGeometry> build_world(const Scenario& scenario);

}  // namespace ballast::sim
