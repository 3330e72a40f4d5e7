#include "core/kinematics/normal_equations.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace mc {

TreeSymmetricMatrix::TreeSymmetricMatrix(const Model& model) : row_offset_(model.num_dof() + 1, 0) {
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.link(l);
    const std::vector<int>& support = model.LinkSupport(l);
    // The link's own DOF end its support; DOF k's chain is the prefix up to k.
    const int own_begin = static_cast<int>(support.size()) - link.num_dof;
    for (int k = 0; k < link.num_dof; ++k) {
      MC_CHECK(support[own_begin + k] == link.first_dof + k)
          << "LinkSupport must end with the link's own DOF";
      row_offset_[link.first_dof + k + 1] = own_begin + k + 1;  // lengths, summed below
    }
  }
  for (int k = 0; k < size(); ++k) row_offset_[k + 1] += row_offset_[k];
  chain_.resize(row_offset_.back());
  for (int k = 0; k < size(); ++k) {
    const std::vector<int>& support = model.LinkSupport(model.dof(k).link);
    for (int p = 0; p < row_length(k); ++p) chain_[row_offset_[k] + p] = support[p];
  }
  values_.setZero(row_offset_.back());
  row_start_.assign(size(), 0);
  factor_row_start_.assign(size(), 0);
}

void TreeSymmetricMatrix::SetRowStart(int k, int start) {
  MC_CHECK(start >= 0 && start < row_length(k))
      << "row " << k << " has " << row_length(k) << " entries, start " << start;
  row_start_[k] = start;
}

Eigen::MatrixXd TreeSymmetricMatrix::ToDense() const {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(size(), size());
  for (int k = 0; k < size(); ++k) {
    for (int p = 0; p < row_length(k); ++p) {
      dense(k, chain(k)[p]) = row(k)[p];
      dense(chain(k)[p], k) = row(k)[p];
    }
  }
  return dense;
}

bool TreeSymmetricMatrix::FactorLtdl() {
  double* f = values_.data();
  const int* offset = row_offset_.data();
  const int* chain = chain_.data();
  factor_row_start_ = row_start_;
  int* start = factor_row_start_.data();
  // Eliminating DOF k (leaves first) updates only its ancestors' rows, over
  // their chains, which are prefixes of k's: no fill-in beyond k's own
  // non-zeros. L(k, i) replaces entry (k, i), D(k) the diagonal.
  for (int k = size() - 1; k >= 0; --k) {
    double* fk = f + offset[k];
    const int length = offset[k + 1] - offset[k];
    const double pivot = fk[length - 1];
    if (!(pivot > 0) || !std::isfinite(pivot)) return false;
    const double inverse_pivot = 1 / pivot;
    const int first = start[k];
    for (int p = length - 2; p >= first; --p) {
      if (fk[p] == 0) continue;
      const double a = fk[p] * inverse_pivot;
      const int i = chain[offset[k] + p];
      double* fi = f + offset[i];
      for (int j = first; j <= p; ++j) fi[j] -= a * fk[j];
      if (first < start[i]) start[i] = first;
      fk[p] = a;
    }
  }
  return true;
}

void TreeSymmetricMatrix::SolveLtdl(Eigen::Ref<Eigen::VectorXd> x) const {
  MC_CHECK(x.size() == size()) << "SolveLtdl: x has " << x.size() << " entries, not " << size();
  const double* f = values_.data();
  const int* offset = row_offset_.data();
  const int* chain = chain_.data();
  const int* start = factor_row_start_.data();
  for (int k = size() - 1; k >= 0; --k) {  // L^T y = x, L unit lower triangular
    const double xk = x[k];
    if (xk == 0) continue;
    for (int p = offset[k] + start[k]; p < offset[k + 1] - 1; ++p) x[chain[p]] -= f[p] * xk;
  }
  for (int k = 0; k < size(); ++k) x[k] /= f[offset[k + 1] - 1];  // D
  for (int k = 0; k < size(); ++k) {                              // L x = y
    double sum = x[k];
    for (int p = offset[k] + start[k]; p < offset[k + 1] - 1; ++p) sum -= f[p] * x[chain[p]];
    x[k] = sum;
  }
}

MarkerNormalEquations::MarkerNormalEquations(const Model& model)
    : hessian_(model),
      curvature_(model),
      gradient_(Eigen::VectorXd::Zero(model.num_dof())),
      weight_(model.num_links(), 0),
      first_moment_(model.num_links()),
      second_moment_(model.num_links()),
      residual_sum_(model.num_links()),
      residual_moment_(model.num_links()),
      residual_outer_(model.num_links()),
      angular_(model.num_dof()),
      linear_(model.num_dof()),
      dof_link_(model.num_dof()),
      rotation_triple_(model.num_dof(), -1) {
  for (int k = 0; k < model.num_dof(); ++k) dof_link_[k] = model.dof(k).link;
  for (const Link& link : model.links()) {
    const JointType type = link.joint.type;
    if (type != JointType::kBall && type != JointType::kFree) continue;
    const int first = link.first_dof + (type == JointType::kFree ? 3 : 0);
    for (int k = 0; k < 3; ++k) rotation_triple_[first + k] = first;
  }
}

void MarkerNormalEquations::Build(const Model& model, const KinematicsData& data,
                                  const Eigen::Ref<const MarkerPositions>& targets,
                                  const std::vector<char>& use, bool second_order) {
  MC_CHECK(static_cast<int>(weight_.size()) == model.num_links() &&
           hessian_.size() == model.num_dof() && targets.rows() == model.num_markers() &&
           static_cast<int>(use.size()) == model.num_markers())
      << "MarkerNormalEquations: model, targets and use do not match";
  const int num_links = model.num_links();
  const Eigen::Vector3d reference = data.link_origin_in_world[0];
  for (int l = 0; l < num_links; ++l) {
    weight_[l] = 0;
    first_moment_[l].setZero();
    second_moment_[l].setZero();
    residual_sum_[l].setZero();
    residual_moment_[l].setZero();
    if (second_order) residual_outer_[l].setZero();
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!use[m]) continue;
    const Marker& marker = model.marker(m);
    const double w = marker.weight;
    const Eigen::Vector3d p = data.marker_in_world[m] - reference;
    const Eigen::Vector3d residual = data.marker_in_world[m] - targets.row(m).transpose();
    const Eigen::Vector3d wp = w * p;
    const int l = marker.link;
    weight_[l] += w;
    first_moment_[l] += wp;
    second_moment_[l].noalias() += wp * p.transpose();
    residual_sum_[l] += w * residual;
    residual_moment_[l] += wp.cross(residual);
    if (second_order) residual_outer_[l].noalias() += (w * residual) * p.transpose();
  }
  for (int l = num_links - 1; l > 0; --l) {
    const int parent = model.link(l).parent;
    if (weight_[l] == 0) continue;
    weight_[parent] += weight_[l];
    first_moment_[parent] += first_moment_[l];
    second_moment_[parent] += second_moment_[l];
    residual_sum_[parent] += residual_sum_[l];
    residual_moment_[parent] += residual_moment_[l];
    if (second_order) residual_outer_[parent] += residual_outer_[l];
  }
  // A unit increment of DOF k moves p by angular x p + linear: for a rotation
  // about u through o that is u x (p - o), so angular = u, linear = o x u.
  const bool any_coupled = !data.dof_coupled.empty();
  for (int k = 0; k < model.num_dof(); ++k) {
    if (weight_[dof_link_[k]] == 0) continue;  // in no used marker's support
    const Eigen::Vector3d& axis = data.dof_axis_in_world[k];
    if (any_coupled && data.dof_coupled[k]) {  // a twist (kinematics.h)
      angular_[k] = axis;
      linear_[k] =
          (data.dof_point_in_world[k] - reference).cross(axis) + data.dof_linear_in_world[k];
    } else if (data.dof_rotational[k]) {
      angular_[k] = axis;
      linear_[k] = (data.dof_point_in_world[k] - reference).cross(axis);
    } else {
      angular_[k].setZero();
      linear_[k] = axis;
    }
  }
  // For DOF j on the chain of k, over the markers of k's subtree (the only
  // ones that depend on both):
  //   H(k, j) = sum w (wk x p + vk) . (wj x p + vj) = wj . a + vj . b,
  //   a = I wk + c x vk,  b = wk x c + W vk,  I = tr(S) 1 - S,
  // with W, c, S the weight, first and second moments; and
  //   g(k) = wk . (sum w p x r) + vk . (sum w r).
  for (int k = 0; k < model.num_dof(); ++k) {
    const int l = dof_link_[k];
    const double w = weight_[l];
    if (w == 0) {
      std::fill(hessian_.row(k), hessian_.row(k) + hessian_.row_length(k), 0.0);
      if (second_order) {
        std::fill(curvature_.row(k), curvature_.row(k) + curvature_.row_length(k), 0.0);
      }
      gradient_[k] = 0;
      continue;
    }
    const Eigen::Vector3d& c = first_moment_[l];
    const Eigen::Matrix3d& s = second_moment_[l];
    const Eigen::Vector3d& wk = angular_[k];
    const Eigen::Vector3d& vk = linear_[k];
    const Eigen::Vector3d a = s.trace() * wk - s * wk + c.cross(vk);
    const Eigen::Vector3d b = wk.cross(c) + w * vk;
    double* row = hessian_.row(k);
    const int* chain = hessian_.chain(k);
    const int length = hessian_.row_length(k);
    for (int p = 0; p < length; ++p) {
      const int j = chain[p];
      row[p] = angular_[j].dot(a) + linear_[j].dot(b);
    }
    gradient_[k] = wk.dot(residual_moment_[l]) + vk.dot(residual_sum_[l]);
    if (!second_order) continue;
    // Moving ancestor j (or k itself) turns the marker velocity of DOF k,
    // wk x p + vk, with the subtree: d/dj = wj x (wk x p + vk), so
    //   S(k, j) = sum w r . (wj x (wk x p + vk)) = wj . e_k,
    //   e_k = M^T wk - tr(M) wk + vk x R,  M = sum w r p^T, R = sum w r
    // ((a x b).(c x d) = (a.c)(b.d) - (a.d)(b.c)). Within a rotation triple
    // the second order of Exp is the symmetric part: (wj . e_k + wk . e_j) / 2.
    const Eigen::Matrix3d& outer = residual_outer_[l];
    const Eigen::Vector3d& sum = residual_sum_[l];
    const double trace = outer.trace();
    const Eigen::Vector3d e_k = outer.transpose() * wk - trace * wk + vk.cross(sum);
    const int triple = rotation_triple_[k];
    double* curvature = curvature_.row(k);
    for (int p = 0; p < length; ++p) {
      const int j = chain[p];
      if (triple >= 0 && rotation_triple_[j] == triple && j != k) {
        const Eigen::Vector3d& wj = angular_[j];
        const Eigen::Vector3d e_j = outer.transpose() * wj - trace * wj + linear_[j].cross(sum);
        curvature[p] = 0.5 * (wj.dot(e_k) + wk.dot(e_j));
      } else {
        curvature[p] = angular_[j].dot(e_k);
      }
    }
  }
}

}  // namespace mc
