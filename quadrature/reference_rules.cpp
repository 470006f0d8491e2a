// nefem — reference quadrature rules: Gauss-Jacobi by Golub-Welsch with a Newton polish,
// collapsed (Stroud conical) simplex rules, and tables of fully symmetric simplex rules.
#include "quadrature/reference_rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "core/error.hpp"

namespace nefem::quad {
namespace {

// ---------------------------------------------------------------------------------------------
// Gauss-Jacobi on [0,1].

// The recurrence, Newton polish and weights run in long double (extended precision on x86), so
// that the rounding of each node to double dominates the error even for large n; the weights
// are then accurate to ~1e-16 relative, also next to the endpoints where they are most sensitive
// to the node position.
using Real = long double;

// Three-term recurrence of the orthonormal polynomials for w(x) = (1-x)^alpha x^beta on [0,1]:
//   x p_k = b[k+1] p_{k+1} + a[k] p_k + b[k] p_{k-1},  p_{-1} = 0,  p_0 = 1/sqrt(mass).
struct Recurrence {
  std::vector<Real> a;  // a[0..n-1]
  std::vector<Real> b;  // b[0] = 0, b[1..n]
  Real mass = 0;        // integral of w over [0,1] = B(alpha+1, beta+1)
};

Real beta_function(Real x, Real y) {
  if (x + y < 170) return std::tgamma(x) / std::tgamma(x + y) * std::tgamma(y);
  return std::exp(std::lgamma(x) + std::lgamma(y) - std::lgamma(x + y));
}

// The classical Jacobi coefficients on [-1,1] (weight (1-t)^alpha (1+t)^beta), mapped to [0,1]
// by x = (1+t)/2.
Recurrence jacobi_recurrence(int n, Real alpha, Real beta) {
  Recurrence r;
  r.a.resize(n);
  r.b.assign(n + 1, 0);
  const Real ab = alpha + beta;
  for (int k = 0; k < n; ++k) {
    const Real s = 2 * k + ab;
    const Real ak =
        k == 0 ? (beta - alpha) / (ab + 2) : (beta - alpha) * (beta + alpha) / (s * (s + 2));
    r.a[k] = (1 + ak) / 2;
  }
  for (int k = 1; k <= n; ++k) {
    const Real s = 2 * k + ab;
    // k = 1 has the factor (k + alpha + beta) / (s - 1) = 1 cancelled (it is 0/0 at ab = -1).
    const Real b2 = k == 1 ? (1 + alpha) * (1 + beta) / ((2 + ab) * (2 + ab) * (3 + ab))
                           : k * (k + alpha) * (k + beta) * (k + ab) / (s * s * (s + 1) * (s - 1));
    r.b[k] = std::sqrt(b2);
  }
  r.mass = beta_function(alpha + 1, beta + 1);
  return r;
}

struct OrthoEval {
  Real pn = 0;           // p_n(x)
  Real dpn = 0;          // p_n'(x)
  Real christoffel = 0;  // sum_{k<n} p_k(x)^2; the Gauss weight at a root is its inverse
};

OrthoEval evaluate(const Recurrence& r, int n, Real x) {
  Real p_prev = 0, p = 1 / std::sqrt(r.mass), dp_prev = 0, dp = 0;
  OrthoEval e;
  e.christoffel = p * p;
  for (int k = 0; k < n; ++k) {
    const Real p_next = ((x - r.a[k]) * p - r.b[k] * p_prev) / r.b[k + 1];
    const Real dp_next = (p + (x - r.a[k]) * dp - r.b[k] * dp_prev) / r.b[k + 1];
    if (k + 1 < n) e.christoffel += p_next * p_next;
    p_prev = p;
    p = p_next;
    dp_prev = dp;
    dp = dp_next;
  }
  e.pn = p;
  e.dpn = dp;
  return e;
}

// Newton on p_n from an eigenvalue of the Jacobi matrix; stops when the step stops shrinking.
Real polish_root(const Recurrence& r, int n, Real x) {
  Real last_step = std::numeric_limits<Real>::infinity();
  for (int it = 0; it < 8; ++it) {
    const OrthoEval e = evaluate(r, n, x);
    if (e.dpn == 0) break;
    const Real step = e.pn / e.dpn;
    if (!(std::abs(step) < last_step) || std::abs(step) > 1e-6L) break;
    x -= step;
    last_step = std::abs(step);
    if (last_step <= 2 * std::numeric_limits<Real>::epsilon() * std::abs(x)) break;
  }
  return x;
}

void check_gauss_arguments(const char* who, int n, double alpha, double beta) {
  if (n < 1 || n > kMaxGaussPoints) {
    throw_bad_usage(std::string(who) + ": number of points must be in [1, " +
                    std::to_string(kMaxGaussPoints) + "], got " + std::to_string(n));
  }
  if (!(alpha > -1.0) || !(beta > -1.0) || !std::isfinite(alpha) || !std::isfinite(beta)) {
    throw_bad_usage(std::string(who) + ": Jacobi exponents must be finite and > -1, got alpha=" +
                    std::to_string(alpha) + ", beta=" + std::to_string(beta));
  }
}

Rule1D gauss_jacobi_impl(int n, double alpha, double beta) {
  const Recurrence r = jacobi_recurrence(n, alpha, beta);
  std::vector<Real> x(n);
  if (n == 1) {
    x[0] = r.a[0];
  } else {
    Eigen::VectorXd diag(n), sub(n - 1);
    for (int k = 0; k < n; ++k) diag[k] = static_cast<double>(r.a[k]);
    for (int k = 0; k + 1 < n; ++k) sub[k] = static_cast<double>(r.b[k + 1]);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver;
    solver.computeFromTridiagonal(diag, sub, Eigen::EigenvaluesOnly);
    if (solver.info() != Eigen::Success) {
      throw Error(ErrorKind::Internal, "gauss_jacobi: tridiagonal eigensolver did not converge");
    }
    // With alpha == beta the rule is symmetric about 1/2: polish the lower half and mirror it.
    const bool symmetric = alpha == beta;
    const int polished = symmetric ? n / 2 : n;
    for (int i = 0; i < polished; ++i) x[i] = polish_root(r, n, solver.eigenvalues()[i]);
    if (symmetric) {
      for (int i = 0; i < n / 2; ++i) x[n - 1 - i] = 1 - x[i];
      if (n % 2 == 1) x[n / 2] = 0.5L;
    }
  }
  Rule1D rule;
  rule.degree = 2 * n - 1;
  rule.points.resize(n);
  rule.weights.resize(n);
  for (int i = 0; i < n; ++i) {
    rule.points[i] = static_cast<double>(x[i]);
    rule.weights[i] = static_cast<double>(1 / evaluate(r, n, x[i]).christoffel);
  }
  return rule;
}

// ---------------------------------------------------------------------------------------------
// Symmetric simplex tables.

// One orbit: a barycentric generator (its distinct permutations are the points) and the weight
// of each point for a domain of unit measure.
template <int N>
struct Orbit {
  std::array<double, N> bary;
  double weight;
};

template <int N>
struct Table {
  int degree;
  std::vector<Orbit<N>> orbits;
};

using TriOrbit = Orbit<3>;
using TetOrbit = Orbit<4>;

TriOrbit s3(double w) {
  return {{1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0}, w};
}
TriOrbit s21(double a, double w) {
  return {{a, a, 1.0 - 2.0 * a}, w};
}
TriOrbit s111(double a, double b, double w) {
  return {{a, b, 1.0 - a - b}, w};
}
TetOrbit s4(double w) {
  return {{0.25, 0.25, 0.25, 0.25}, w};
}
TetOrbit s31(double a, double w) {
  return {{a, a, a, 1.0 - 3.0 * a}, w};
}
TetOrbit s22(double a, double w) {
  return {{a, a, 0.5 - a, 0.5 - a}, w};
}
TetOrbit s211(double a, double b, double w) {
  return {{a, a, b, 1.0 - 2.0 * a - b}, w};
}

// Triangle tables, ascending in degree and in size; interior points, positive weights.
// Degrees 1, 2, 4, 5 are closed forms: the centroid, the 3-point interior rule, the 6-point rule
// of Strang-Fix and Dunavant, and Radon's 7-point rule. The others are Dunavant's rules (IJNME
// 21, 1985), re-solved by Gauss-Newton on all their moment equations in 40- to 60-digit
// arithmetic (residuals below 1e-40) and rounded; the tests check each to round-off.
const std::vector<Table<3>>& triangle_tables() {
  static const std::vector<Table<3>> tables = [] {
    const double s10 = std::sqrt(10.0);
    const double r4 = std::sqrt(38.0 - 44.0 * std::sqrt(0.4));
    const double q4 = std::sqrt(213125.0 - 53320.0 * s10);
    const double s15 = std::sqrt(15.0);
    return std::vector<Table<3>>{
        {1, {s3(1.0)}},
        {2, {s21(1.0 / 6.0, 1.0 / 3.0)}},
        {4,
         {s21((8.0 - s10 + r4) / 18.0, (620.0 + q4) / 3720.0),
          s21((8.0 - s10 - r4) / 18.0, (620.0 - q4) / 3720.0)}},
        {5,
         {s3(9.0 / 40.0), s21((6.0 + s15) / 21.0, (155.0 + s15) / 1200.0),
          s21((6.0 - s15) / 21.0, (155.0 - s15) / 1200.0)}},
        {6,  // 12 points
         {s21(0.24928674517091042129, 0.11678627572637936603),
          s21(0.063089014491502228340, 0.050844906370206816921),
          s111(0.053145049844816947353, 0.31035245103378440542, 0.082851075618373575194)}},
        {8,  // 16 points
         {s3(0.14431560767778716825), s21(0.45929258829272315603, 0.095091634267284624794),
          s21(0.17056930775176020662, 0.10321737053471825028),
          s21(0.050547228317030975458, 0.032458497623198080311),
          s111(0.0083947774099576053372, 0.26311282963463811342, 0.027230314174434994265)}},
        {9,  // 19 points
         {s3(0.097135796282798833819), s21(0.48968251919873762778, 0.031334700227139070537),
          s21(0.43708959149293663727, 0.077827541004774279317),
          s21(0.18820353561903273024, 0.079647738927210253033),
          s21(0.044729513394452709865, 0.025577675658698031262),
          s111(0.036838412054736283635, 0.22196298916076569568, 0.043283539377289377289)}},
        {10,  // 25 points
         {s3(0.090817990382753580095), s21(0.48557763338365737737, 0.036725957756466704717),
          s21(0.10948157548503705480, 0.045321059435527934783),
          s111(0.14170721941487995476, 0.30793983876412095017, 0.072757916845420108604),
          s111(0.025003534762686386074, 0.24667256063990269392, 0.028327242531057484837),
          s111(0.0095408154002994575802, 0.066803251012200265774, 0.0094216669637328234599)}},
        {12,  // 33 points
         {s21(0.48821738977380488256, 0.025731066440455335418),
          s21(0.43972439229446027298, 0.043692544538038402135),
          s21(0.27121038501211592235, 0.062858224217885100354),
          s21(0.12757614554158592467, 0.034796112930708942989),
          s21(0.021317350453210370247, 0.0061662610515590172339),
          s111(0.11534349453469799917, 0.27571326968551419397, 0.040371557766380929518),
          s111(0.022838332222257029610, 0.28132558098993954825, 0.022356773202303445712),
          s111(0.025734050548330228168, 0.11625191590759714124, 0.017316231108658892372)}},
        {13,  // 37 points
         {s3(0.052520923400802439966), s21(0.49504818493970457638, 0.011280145209329590994),
          s21(0.46871663510957410335, 0.031423518362453943917),
          s21(0.41452133680127699867, 0.047072502504194499068),
          s21(0.22939957204283091550, 0.047363586536354912903),
          s21(0.11442449519633034678, 0.031167529045793899015),
          s21(0.024811391363458944277, 0.0079757714650743497896),
          s111(0.094853828379577887567, 0.26879499705876155646, 0.036848402728732153795),
          s111(0.018100773278806695795, 0.29173006673428763928, 0.017401463303821878368),
          s111(0.022233076674090179252, 0.12635738549166858796, 0.015521786839044963332)}},
        {14,  // 42 points
         {s21(0.48896391036217863868, 0.021883581369428890641),
          s21(0.41764471934045392251, 0.032788353544125350641),
          s21(0.27347752830883865975, 0.051774104507291586315),
          s21(0.17720553241254343696, 0.042162588736993017538),
          s21(0.061799883090872601267, 0.014433699669776667602),
          s21(0.019390961248701048178, 0.0049234036024000816818),
          s111(0.057124757403647939036, 0.17226668782135557838, 0.024665753212563673963),
          s111(0.092916249356971824758, 0.33686145979634500174, 0.038571510787060683228),
          s111(0.014646950055654409671, 0.29837288213625775297, 0.014436308113533840496),
          s111(0.0012683309328720250872, 0.11897449769695684540, 0.0050102288385006717699)}},
        {17,  // 61 points
         {s3(0.033437199290802723911), s21(0.49717054055677422651, 0.0050934154405071681260),
          s21(0.48217632262462314883, 0.014670864527639189800),
          s21(0.45023996902077828731, 0.024350878353672377619),
          s21(0.40026623937739506607, 0.031107550868969312561),
          s21(0.25214126797095013566, 0.031257111218620540129),
          s21(0.16204700465845410347, 0.024815654339665985609),
          s21(0.075875882260749340868, 0.014056073070558082680),
          s21(0.015654726967821417820, 0.0031946761737786645269),
          s111(0.010186928826920898705, 0.33431986736365279393, 0.0081196553189937734358),
          s111(0.13544087167103720910, 0.29222153779693877683, 0.026805742283162341149),
          s111(0.054423924290585863280, 0.31957488542319432997, 0.018459993210821124286),
          s111(0.012868560833634983956, 0.19070422419228827309, 0.0084768685343271967856),
          s111(0.067165782413516666313, 0.18048321164875435237, 0.018292796770023900391),
          s111(0.014663182224829159817, 0.080711313679561808420, 0.0066656320041655494426)}},
    };
  }();
  return tables;
}

// Tetrahedron tables, ascending in degree and in size; interior points, positive weights.
// Degree 3 is a closed-form 8-point rule (below); degrees 5, 6, 8 are the classical 14-point
// rule, Keast's 24-point rule and a 56-point rule, re-solved like the triangle tables.
const std::vector<Table<4>>& tet_tables() {
  static const std::vector<Table<4>> tables = [] {
    const double s5 = std::sqrt(5.0);
    // Two S31 orbits, u = a - 1/4, orbit masses W1 + W2 = 1: exactness to degree 3 reads
    // W1 u1^2 + W2 u2^2 = 1/80 and W1 u1^3 + W2 u2^3 = -1/960. Eliminating W1 leaves a quadratic
    // in u2, real iff 3840 u1^3 - 36 u1 + 1 >= 0; positive weights and interior points then
    // need u1 in [0.07758, 1/12). Its lower end, a root of the cubic where u2 is a double root,
    // keeps the points farthest from the faces (smallest barycentric coordinate 0.0173).
    const double u1 = std::cos(std::acos(-s5 / 3.0) / 3.0) / (4.0 * s5);
    const double u2 = -(12.0 * u1 + 1.0) / (2.0 * (12.0 - 960.0 * u1 * u1));
    const double w1 = (1.0 / 80.0 - u2 * u2) / (u1 * u1 - u2 * u2);
    return std::vector<Table<4>>{
        {1, {s4(1.0)}},
        {2, {s31((5.0 - s5) / 20.0, 0.25)}},
        {3, {s31(0.25 + u1, 0.25 * w1), s31(0.25 + u2, 0.25 * (1.0 - w1))}},
        {5,  // 14 points
         {s31(0.092735250310891226402, 0.073493043116361949544),
          s31(0.31088591926330060980, 0.11268792571801585080),
          s22(0.045503704125649649492, 0.042546020777081466438)}},
        {6,  // 24 points
         {s31(0.21460287125915202929, 0.039922750258167492100),
          s31(0.040673958534611353116, 0.010077211055320642948),
          s31(0.32233789014227551034, 0.055357181543654722095),
          s211(0.063661001875017525299, 0.26967233145831580803, 0.048214285714285714286)}},
        {8,  // 56 points
         {s31(0.014952065153067303603, 0.0010373112336144451186),
          s211(0.034096021196261254188, 0.15183194916594109145, 0.0096016645399478618602),
          s211(0.046205150415002146104, 0.35493405606398213892, 0.016449397679823068550),
          s211(0.22819046106876017023, 0.0055147549744781097350, 0.015374776651331266066),
          s211(0.35230526008799244556, 0.099205720249453518942, 0.029352011837522725099),
          s31(0.13447833479299325661, 0.036629136640510790157)}},
    };
  }();
  return tables;
}

template <int Dim>
Rule<Dim> expand(const Table<Dim + 1>& table, double measure) {
  Rule<Dim> rule;
  rule.degree = table.degree;
  for (const auto& orbit : table.orbits) {
    std::array<double, Dim + 1> l = orbit.bary;
    std::sort(l.begin(), l.end());
    do {  // distinct permutations; the last barycentric coordinate is implied
      std::array<double, Dim> p;
      std::copy_n(l.begin(), Dim, p.begin());
      rule.points.push_back(p);
      rule.weights.push_back(orbit.weight * measure);
    } while (std::next_permutation(l.begin(), l.end()));
  }
  return rule;
}

template <int Dim>
Rule<Dim> first_covering(const std::vector<Table<Dim + 1>>& tables, int degree, double measure) {
  for (const auto& t : tables) {
    if (t.degree >= degree) return expand<Dim>(t, measure);
  }
  Rule<Dim> empty;
  empty.degree = -1;
  return empty;
}

void check_degree(const char* who, int degree) {
  if (degree < 0 || degree > kMaxSimplexDegree) {
    throw_bad_usage(std::string(who) + ": degree must be in [0, " +
                    std::to_string(kMaxSimplexDegree) + "], got " + std::to_string(degree));
  }
}

// Points per direction of the collapsed rules: n Gauss points are exact to 2n - 1.
int collapsed_points(int degree) {
  return degree / 2 + 1;
}

}  // namespace

Rule1D gauss_legendre(int n) {
  check_gauss_arguments("gauss_legendre", n, 0.0, 0.0);
  return gauss_jacobi_impl(n, 0.0, 0.0);
}

Rule1D gauss_jacobi(int n, double alpha, double beta) {
  check_gauss_arguments("gauss_jacobi", n, alpha, beta);
  return gauss_jacobi_impl(n, alpha, beta);
}

// x = s, y = t (1 - s): dx dy = (1 - s) ds dt, so s carries the weight (1-s)^1.
TriangleRule stroud_triangle(int degree) {
  check_degree("stroud_triangle", degree);
  const int n = collapsed_points(degree);
  const Rule1D gs = gauss_jacobi_impl(n, 1.0, 0.0);
  const Rule1D gt = gauss_jacobi_impl(n, 0.0, 0.0);
  TriangleRule rule;
  rule.degree = 2 * n - 1;
  rule.points.reserve(n * n);
  rule.weights.reserve(n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double s = gs.points[i], t = gt.points[j];
      rule.points.push_back({s, t * (1.0 - s)});
      rule.weights.push_back(gs.weights[i] * gt.weights[j]);
    }
  }
  return rule;
}

// x = r, y = s (1 - r), z = t (1 - s)(1 - r): dV = (1 - r)^2 (1 - s) dr ds dt.
TetRule stroud_tet(int degree) {
  check_degree("stroud_tet", degree);
  const int n = collapsed_points(degree);
  const Rule1D gr = gauss_jacobi_impl(n, 2.0, 0.0);
  const Rule1D gs = gauss_jacobi_impl(n, 1.0, 0.0);
  const Rule1D gt = gauss_jacobi_impl(n, 0.0, 0.0);
  TetRule rule;
  rule.degree = 2 * n - 1;
  rule.points.reserve(n * n * n);
  rule.weights.reserve(n * n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        const double r = gr.points[i], s = gs.points[j], t = gt.points[k];
        rule.points.push_back({r, s * (1.0 - r), t * (1.0 - s) * (1.0 - r)});
        rule.weights.push_back(gr.weights[i] * gs.weights[j] * gt.weights[k]);
      }
    }
  }
  return rule;
}

TriangleRule symmetric_triangle(int degree) {
  check_degree("symmetric_triangle", degree);
  return first_covering<2>(triangle_tables(), degree, 0.5);
}

TetRule symmetric_tet(int degree) {
  check_degree("symmetric_tet", degree);
  return first_covering<3>(tet_tables(), degree, 1.0 / 6.0);
}

TriangleRule triangle_rule(int degree) {
  check_degree("triangle_rule", degree);
  TriangleRule sym = symmetric_triangle(degree);
  const std::size_t n = collapsed_points(degree);
  if (sym.size() > 0 && sym.size() <= n * n) return sym;
  return stroud_triangle(degree);
}

TetRule tet_rule(int degree) {
  check_degree("tet_rule", degree);
  TetRule sym = symmetric_tet(degree);
  const std::size_t n = collapsed_points(degree);
  if (sym.size() > 0 && sym.size() <= n * n * n) return sym;
  return stroud_tet(degree);
}

}  // namespace nefem::quad
