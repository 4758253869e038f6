// C++ side of the kdl_shim crate: an orocos KDL chain built from URDF text by
// kdl_parser, with FK and Jacobian solvers and pre-allocated buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>

#include "rust/cxx.h"

namespace kdl_shim {

// A KDL::Tree parsed from URDF text.
class KdlTree {
 public:
  explicit KdlTree(KDL::Tree tree);
  bool has_segment(rust::Str name) const;
  std::size_t segment_count() const;
  const KDL::Tree& tree() const { return tree_; }

 private:
  KDL::Tree tree_;
};

// A KDL::Chain with its FK and Jacobian solvers. Not copyable or movable: the
// solvers keep a reference to `chain_`, so it lives behind a unique_ptr.
class KdlChain {
 public:
  explicit KdlChain(KDL::Chain chain);
  KdlChain(const KdlChain&) = delete;
  KdlChain& operator=(const KdlChain&) = delete;

  std::size_t dof() const;
  std::size_t segment_count() const;
  rust::Vec<rust::String> joint_names() const;

  // Tip pose in the root frame: out[0..3] position (m), out[3..12] rotation
  // matrix row-major. Returns KDL's error code (0 = success).
  std::int32_t forward_kinematics(rust::Slice<const double> q,
                                  rust::Slice<double> out);
  // 6 x dof Jacobian, column-major into out (6 * dof values), rows
  // [vx vy vz wx wy wz], root frame, tip reference point. Returns KDL's error
  // code (0 = success).
  std::int32_t jacobian(rust::Slice<const double> q, rust::Slice<double> out);
  // KDL's text for an error code returned by the FK or the Jacobian solver.
  rust::String fk_error_text(std::int32_t code) const;
  rust::String jacobian_error_text(std::int32_t code) const;

 private:
  // Declared first: the solvers below hold references to it.
  KDL::Chain chain_;
  KDL::ChainFkSolverPos_recursive fk_solver_;
  KDL::ChainJntToJacSolver jac_solver_;
  KDL::JntArray q_;
  KDL::Frame frame_;
  KDL::Jacobian jac_;
};

// kdl_parser::treeFromString; throws std::runtime_error when it fails.
std::unique_ptr<KdlTree> tree_from_urdf_string(rust::Str urdf);

// KDL::Tree::getChain(root, tip); throws std::runtime_error when it fails.
std::unique_ptr<KdlChain> chain_from_tree(const KdlTree& tree, rust::Str root,
                                          rust::Str tip);

}  // namespace kdl_shim
