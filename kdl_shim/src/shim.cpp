// C++ side of the kdl_shim crate (see include/shim.h).
#include "kdl_shim/include/shim.h"

#include <stdexcept>
#include <utility>

#include <kdl_parser/kdl_parser.hpp>

namespace kdl_shim {

KdlTree::KdlTree(KDL::Tree tree) : tree_(std::move(tree)) {}

bool KdlTree::has_segment(rust::Str name) const {
  const auto& segments = tree_.getSegments();
  return segments.find(std::string(name)) != segments.end();
}

std::size_t KdlTree::segment_count() const { return tree_.getNrOfSegments(); }

KdlChain::KdlChain(KDL::Chain chain)
    : chain_(std::move(chain)),
      fk_solver_(chain_),
      jac_solver_(chain_),
      q_(chain_.getNrOfJoints()),
      frame_(KDL::Frame::Identity()),
      jac_(chain_.getNrOfJoints()) {}

std::size_t KdlChain::dof() const { return chain_.getNrOfJoints(); }

std::size_t KdlChain::segment_count() const {
  return chain_.getNrOfSegments();
}

rust::Vec<rust::String> KdlChain::joint_names() const {
  rust::Vec<rust::String> names;
  for (const auto& segment : chain_.segments) {
    const KDL::Joint& joint = segment.getJoint();
    if (joint.getType() != KDL::Joint::None) {
      names.push_back(rust::String(joint.getName()));
    }
  }
  return names;
}

std::int32_t KdlChain::forward_kinematics(rust::Slice<const double> q,
                                          rust::Slice<double> out) {
  if (q.size() != q_.rows() || out.size() != 12) {
    return KDL::SolverI::E_SIZE_MISMATCH;
  }
  for (std::size_t i = 0; i < q.size(); ++i) {
    q_(i) = q[i];
  }
  const int rc = fk_solver_.JntToCart(q_, frame_);
  if (rc < 0) {
    return rc;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    out[i] = frame_.p(i);
  }
  for (std::size_t i = 0; i < 9; ++i) {
    out[3 + i] = frame_.M.data[i];  // KDL::Rotation stores row-major.
  }
  return rc;
}

std::int32_t KdlChain::jacobian(rust::Slice<const double> q,
                                rust::Slice<double> out) {
  const std::size_t n = q_.rows();
  if (q.size() != n || out.size() != 6 * n) {
    return KDL::SolverI::E_SIZE_MISMATCH;
  }
  for (std::size_t i = 0; i < n; ++i) {
    q_(i) = q[i];
  }
  const int rc = jac_solver_.JntToJac(q_, jac_);
  if (rc < 0) {
    return rc;
  }
  // Eigen's default storage is column-major, as is `out`.
  const double* data = jac_.data.data();
  for (std::size_t i = 0; i < 6 * n; ++i) {
    out[i] = data[i];
  }
  return rc;
}

rust::String KdlChain::fk_error_text(std::int32_t code) const {
  return rust::String(fk_solver_.strError(code));
}

rust::String KdlChain::jacobian_error_text(std::int32_t code) const {
  return rust::String(jac_solver_.strError(code));
}

std::unique_ptr<KdlTree> tree_from_urdf_string(rust::Str urdf) {
  KDL::Tree tree;
  if (!kdl_parser::treeFromString(std::string(urdf), tree)) {
    throw std::runtime_error(
        "kdl_parser::treeFromString rejected the URDF (its reason is "
        "printed on stderr by console_bridge)");
  }
  return std::make_unique<KdlTree>(std::move(tree));
}

std::unique_ptr<KdlChain> chain_from_tree(const KdlTree& tree, rust::Str root,
                                          rust::Str tip) {
  KDL::Chain chain;
  const std::string root_name(root);
  const std::string tip_name(tip);
  if (!tree.tree().getChain(root_name, tip_name, chain)) {
    throw std::runtime_error("KDL::Tree::getChain('" + root_name + "', '" +
                             tip_name + "') failed");
  }
  return std::make_unique<KdlChain>(std::move(chain));
}

}  // namespace kdl_shim
