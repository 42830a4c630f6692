#pragma once
// Small fixed-size vector and quaternion algebra usable on host and device.
// Quaternions are (w, x, y, z), scalar first, and rotate body -> lab.
#include "kokkos_compat.hpp"
#include <cmath>

namespace cntdem {

template <class T>
struct Vec3 {
  T x, y, z;
  KOKKOS_INLINE_FUNCTION Vec3() : x(0), y(0), z(0) {}
  KOKKOS_INLINE_FUNCTION Vec3(T a, T b, T c) : x(a), y(b), z(c) {}
  KOKKOS_INLINE_FUNCTION Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  KOKKOS_INLINE_FUNCTION Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  KOKKOS_INLINE_FUNCTION Vec3 operator-() const { return {-x, -y, -z}; }
  KOKKOS_INLINE_FUNCTION Vec3 operator*(T s) const { return {x * s, y * s, z * s}; }
  KOKKOS_INLINE_FUNCTION Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  KOKKOS_INLINE_FUNCTION Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
};
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> operator*(T s, const Vec3<T>& v) {
  return v * s;
}
template <class T>
KOKKOS_INLINE_FUNCTION T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
KOKKOS_INLINE_FUNCTION T norm(const Vec3<T>& a) {
  return math::sqrt(dot(a, a));
}

}  // namespace cntdem

// Vec3 sums in Kokkos reductions (a GPU's lanes splitting a row, kernels/row_policy.hpp)
namespace Kokkos {
template <class T>
struct reduction_identity<cntdem::Vec3<T>> {
  KOKKOS_FORCEINLINE_FUNCTION static cntdem::Vec3<T> sum() { return cntdem::Vec3<T>(); }
};
}  // namespace Kokkos

namespace cntdem {

template <class T>
struct Quat {
  T w, x, y, z;
  KOKKOS_INLINE_FUNCTION Quat() : w(1), x(0), y(0), z(0) {}
  KOKKOS_INLINE_FUNCTION Quat(T a, T b, T c, T d) : w(a), x(b), y(c), z(d) {}
};
template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> operator*(const Quat<T>& a, const Quat<T>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> conj(const Quat<T>& q) {
  return {q.w, -q.x, -q.y, -q.z};
}
template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> normalized(const Quat<T>& q) {
  const T n = math::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}
// v' = q v q*, body vector to lab frame.
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotate(const Quat<T>& q, const Vec3<T>& v) {
  const Vec3<T> u{q.x, q.y, q.z};
  const Vec3<T> t = cross(u, v) * T(2);
  return v + t * q.w + cross(u, t);
}
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotate_inverse(const Quat<T>& q, const Vec3<T>& v) {
  return rotate(conj(q), v);
}
// Small angles, as a step's rotation is: for |h| <= 1/40 the Taylor series of sin(h) / h to h^8
// and of cos(h) to h^10 are exact to rounding (the first omitted terms are below 1e-22 of the
// value; within 1 ulp of the library's, checked over 10^7 angles), at a few products instead
// of a library call (sin and cos were a tenth of the ring's step). kSmallAngle2 bounds h^2.
constexpr double kSmallAngle2 = 1.0 / 1600.0;
template <class T>
KOKKOS_INLINE_FUNCTION T sinc_series(const T h2) {  // sin(h) / h
  return T(1) - h2 * (T(1.0 / 6) - h2 * (T(1.0 / 120) - h2 * (T(1.0 / 5040) - h2 * T(1.0 / 362880))));
}
template <class T>
KOKKOS_INLINE_FUNCTION T cos_series(const T h2) {  // cos(h)
  return T(1) -
         h2 * (T(0.5) - h2 * (T(1.0 / 24) - h2 * (T(1.0 / 720) - h2 * (T(1.0 / 40320) - h2 * T(1.0 / 3628800)))));
}
// sin(h) and cos(h), by the series for small h.
template <class T>
KOKKOS_INLINE_FUNCTION void sin_cos(const T h, T& s, T& c) {
  const T h2 = h * h;
  if (h2 <= T(kSmallAngle2)) {
    s = h * sinc_series(h2);
    c = cos_series(h2);
  } else {
    s = math::sin(h);
    c = math::cos(h);
  }
}
// Quaternion of the rotation by the rotation vector phi (axis * angle); exact for any angle.
template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> quat_from_rotation_vector(const Vec3<T>& phi) {
  const T a2 = dot(phi, phi);
  const T h2 = T(0.25) * a2;    // the half angle, squared
  if (h2 <= T(kSmallAngle2)) {  // no square root, no division: sin(h) / angle = sinc(h) / 2
    const T s = T(0.5) * sinc_series(h2);
    return {cos_series(h2), phi.x * s, phi.y * s, phi.z * s};
  }
  const T angle = math::sqrt(a2);
  const T s = math::sin(T(0.5) * angle) / angle;
  return {math::cos(T(0.5) * angle), phi.x * s, phi.y * s, phi.z * s};
}
// Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion.
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotation_vector(Quat<T> q) {
  if (q.w < T(0)) q = {-q.w, -q.x, -q.y, -q.z};
  const Vec3<T> u{q.x, q.y, q.z};
  const T s = norm(u);
  if (s < T(1e-30)) return u * T(2);
  const T angle = T(2) * math::atan2(s, q.w);
  return u * (angle / s);
}
// Rodrigues rotation of v about the unit axis k by the angle whose cosine and
// sine are c and s.
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotate_about(const Vec3<T>& v, const Vec3<T>& k, T c, T s) {
  return v * c + cross(k, v) * s + k * (dot(k, v) * (T(1) - c));
}
// The smallest rotation taking unit vector a to unit vector b, applied to v,
// given k = a x b and c = a . b (exact, no trigonometry; a != -b).
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotate_between(const Vec3<T>& v, const Vec3<T>& k, T c) {
  return v * c + cross(k, v) + k * (dot(k, v) / (T(1) + c));
}

}  // namespace cntdem
