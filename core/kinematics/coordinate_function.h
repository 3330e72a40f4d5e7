#pragma once

#include <string>
#include <vector>

namespace mc {

// A smooth function of one coordinate, f(x), with its derivative: what drives
// a coupled joint axis (an OpenSim TransformAxis whose value follows another
// coordinate, e.g. the knee's translations as splines of its flexion).
//   polynomial: scale * sum_i coefficients[i] * x^i (ascending powers;
//               {b, a} is the line a x + b, {c} a constant)
//   spline:     scale * the cubic spline through (knots_x, knots_y) with the
//               end conditions of Forsythe, Malcolm and Moler (third
//               derivatives at the ends from divided differences over four
//               points; a parabola for three, a line for two), continued
//               linearly outside the knots; the interpolant OpenSim's
//               SimmSpline uses.
// Evaluation allocates nothing (the IK's hot loop calls it).
class CoordinateFunction {
 public:
  enum class Kind { kPolynomial, kSpline };

  CoordinateFunction() = default;
  static CoordinateFunction Polynomial(std::vector<double> coefficients, double scale = 1);
  // Throws std::invalid_argument unless there are >= 2 knots, as many y as x,
  // x strictly increasing and everything finite.
  static CoordinateFunction Spline(std::vector<double> knots_x, std::vector<double> knots_y,
                                   double scale = 1);

  Kind kind() const { return kind_; }
  double scale() const { return scale_; }
  const std::vector<double>& coefficients() const { return coefficients_; }
  const std::vector<double>& knots_x() const { return x_; }
  const std::vector<double>& knots_y() const { return y_; }

  double Value(double x) const;
  double Derivative(double x) const;
  // Value and derivative in one pass.
  void Evaluate(double x, double* value, double* derivative) const;

 private:
  Kind kind_ = Kind::kPolynomial;
  double scale_ = 1;
  std::vector<double> coefficients_;  // polynomial, ascending powers
  // Spline: on [x_i, x_i+1], y_i + b_i t + c_i t^2 + d_i t^3 with t = x - x_i.
  std::vector<double> x_, y_, b_, c_, d_;
};

}  // namespace mc
