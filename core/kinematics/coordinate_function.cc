#include "core/kinematics/coordinate_function.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mc {

CoordinateFunction CoordinateFunction::Polynomial(std::vector<double> coefficients, double scale) {
  for (double c : coefficients) {
    if (!std::isfinite(c)) throw std::invalid_argument("a polynomial coefficient is not finite");
  }
  if (!std::isfinite(scale)) throw std::invalid_argument("the function's scale is not finite");
  CoordinateFunction f;
  f.kind_ = Kind::kPolynomial;
  f.scale_ = scale;
  f.coefficients_ = std::move(coefficients);
  return f;
}

CoordinateFunction CoordinateFunction::Spline(std::vector<double> x, std::vector<double> y,
                                              double scale) {
  const int n = static_cast<int>(x.size());
  if (n < 2) throw std::invalid_argument("a spline needs at least 2 knots");
  if (y.size() != x.size()) {
    throw std::invalid_argument("a spline has " + std::to_string(x.size()) + " x values but " +
                                std::to_string(y.size()) + " y values");
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      throw std::invalid_argument("a spline knot is not finite");
    }
    if (i > 0 && !(x[i] > x[i - 1])) {
      throw std::invalid_argument("spline knots must have strictly increasing x");
    }
  }
  if (!std::isfinite(scale)) throw std::invalid_argument("the function's scale is not finite");
  CoordinateFunction f;
  f.kind_ = Kind::kSpline;
  f.scale_ = scale;
  std::vector<double> b(n, 0), c(n, 0), d(n, 0);
  if (n == 2) {
    b[0] = b[1] = (y[1] - y[0]) / (x[1] - x[0]);
  } else {
    // Tridiagonal system for the second derivatives (b diagonal, d off the
    // diagonal, c the right-hand side), then the end conditions.
    const int last = n - 1;
    d[0] = x[1] - x[0];
    c[1] = (y[1] - y[0]) / d[0];
    for (int i = 1; i < last; ++i) {
      d[i] = x[i + 1] - x[i];
      b[i] = 2 * (d[i - 1] + d[i]);
      c[i + 1] = (y[i + 1] - y[i]) / d[i];
      c[i] = c[i + 1] - c[i];
    }
    b[0] = -d[0];
    b[last] = -d[n - 2];
    c[0] = 0;
    c[last] = 0;
    if (n > 3) {
      c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
      c[last] = c[n - 2] / (x[last] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4]);
      c[0] = c[0] * d[0] * d[0] / (x[3] - x[0]);
      c[last] = -c[last] * d[n - 2] * d[n - 2] / (x[last] - x[n - 4]);
    }
    for (int i = 1; i <= last; ++i) {
      const double t = d[i - 1] / b[i - 1];
      b[i] -= t * d[i - 1];
      c[i] -= t * c[i - 1];
    }
    c[last] /= b[last];
    for (int i = n - 2; i >= 0; --i) c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
    b[last] = (y[last] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2 * c[last]);
    for (int i = 0; i < last; ++i) {
      b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2 * c[i]);
      d[i] = (c[i + 1] - c[i]) / d[i];
      c[i] *= 3;
    }
    c[last] *= 3;
    d[last] = d[n - 2];
  }
  f.x_ = std::move(x);
  f.y_ = std::move(y);
  f.b_ = std::move(b);
  f.c_ = std::move(c);
  f.d_ = std::move(d);
  return f;
}

void CoordinateFunction::Evaluate(double x, double* value, double* derivative) const {
  double v = 0, dv = 0;
  if (kind_ == Kind::kPolynomial) {
    for (int i = static_cast<int>(coefficients_.size()) - 1; i >= 0; --i) {  // Horner
      dv = dv * x + v;
      v = v * x + coefficients_[i];
    }
  } else {
    const int n = static_cast<int>(x_.size());
    if (x < x_[0]) {  // linear outside the knots, with the end slopes
      v = y_[0] + (x - x_[0]) * b_[0];
      dv = b_[0];
    } else if (x > x_[n - 1]) {
      v = y_[n - 1] + (x - x_[n - 1]) * b_[n - 1];
      dv = b_[n - 1];
    } else {
      // The interval [x_i, x_i+1] holding x (the last knot belongs to the last one).
      int i = static_cast<int>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
      i = std::clamp(i, 0, n - 2);
      const double t = x - x_[i];
      v = y_[i] + t * (b_[i] + t * (c_[i] + t * d_[i]));
      dv = b_[i] + t * (2 * c_[i] + 3 * t * d_[i]);
    }
  }
  *value = scale_ * v;
  *derivative = scale_ * dv;
}

double CoordinateFunction::Value(double x) const {
  double v, dv;
  Evaluate(x, &v, &dv);
  return v;
}

double CoordinateFunction::Derivative(double x) const {
  double v, dv;
  Evaluate(x, &v, &dv);
  return dv;
}

}  // namespace mc
