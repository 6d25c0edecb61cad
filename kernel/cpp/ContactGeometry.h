// The geometry of a contact (eq. 3), written once for every path: the branch vector from disk
// i to the image of disk j that the pair list names, the overlap test's terms, the distance
// and unit normal, the relative velocity with the deformation of space, its normal and
// tangential parts, and the contact point. The same IEEE operations in the same order on
// every path (the build has -ffp-contract=off), so the same bits.
//
// Templates over lane traits T: T::V the value of one lane set (double for the scalar paths,
// ScalarLane in Contacts.h; a vector of T::W doubles for the SIMD paths, SimdKernels.h),
// T::set1 a constant in every lane and T::sqrt the correctly rounded square root. The test
// d2 < reach^2 and the coincident centres stay with the callers (a branch on the scalar
// paths, a mask on the SIMD ones).
//
// Shared with the SIMD translation units (-mavx2, -mavx512f), so it holds templates only and
// calls nothing: an instantiation over a SIMD unit's traits (declared in an unnamed namespace)
// has internal linkage, and one over ScalarLane is made by the generic units only, so the
// linker never picks a copy compiled for another instruction set (see Paths.h).
#pragma once

#define FLOEDEM_GEOMETRY_INLINE __attribute__((always_inline)) inline

namespace floedem {

// a vector of the plane in every lane
template <class T>
struct Plane {
    typename T::V x, y;
};

// The branch vector x_j - x_i to the image of j shifted by (sx, sy) cells of sides (lx, ly).
template <class T>
FLOEDEM_GEOMETRY_INLINE Plane<T> branch(typename T::V xi, typename T::V yi, typename T::V xj,
                                        typename T::V yj, typename T::V sx, typename T::V sy,
                                        typename T::V lx, typename T::V ly) {
    return {(xj - xi) + sx * lx, (yj - yi) + sy * ly};
}

// r_i + r_j and the squared distance |b|^2: the disks overlap where d2 < reach^2.
template <class T>
struct Reach {
    typename T::V reach, d2;
};
template <class T>
FLOEDEM_GEOMETRY_INLINE Reach<T> reach(Plane<T> b, typename T::V ri, typename T::V rj) {
    return {ri + rj, b.x * b.x + b.y * b.y};
}

// The distance d, the unit normal n from i to j and the tangent t = (-n_y, n_x), for d2 > 0.
template <class T>
struct Normal {
    typename T::V d, nx, ny, tx, ty;
};
template <class T>
FLOEDEM_GEOMETRY_INLINE Normal<T> normal(Plane<T> b, typename T::V d2) {
    const typename T::V d = T::sqrt(d2);
    const typename T::V inv_d = T::set1(1.0) / d;
    const typename T::V nx = b.x * inv_d, ny = b.y * inv_d;
    return {d, nx, ny, -ny, nx};
}

// eq. (3): the velocity of j relative to i, translation and the deformation of space
// eps_s = diag(-ex, -ey) on the branch vector; rotation enters the tangential part only.
template <class T>
FLOEDEM_GEOMETRY_INLINE Plane<T> relative_velocity(typename T::V vxi, typename T::V vyi,
                                                   typename T::V vxj, typename T::V vyj,
                                                   typename T::V ex, typename T::V ey,
                                                   Plane<T> b) {
    return {(vxj - vxi) - ex * b.x, (vyj - vyi) - ey * b.y};
}

// u . n: with u the relative velocity, the separating speed U_n (> 0 opens).
template <class T>
FLOEDEM_GEOMETRY_INLINE typename T::V along_normal(const Normal<T>& n, Plane<T> u) {
    return u.x * n.nx + u.y * n.ny;
}

// U_t = u . t - omega_i r_i - omega_j r_j: the tangential relative velocity at the contact
// point, wri = omega_i r_i and wrj = omega_j r_j the spins times the lever arms.
template <class T>
FLOEDEM_GEOMETRY_INLINE typename T::V along_tangent(const Normal<T>& n, Plane<T> u,
                                                    typename T::V wri, typename T::V wrj) {
    return ((u.x * n.tx + u.y * n.ty) - wri) - wrj;
}

// The contact point: on the line of centres (unit normal nx, ny from i), in the middle of the
// overlap reach - d.
template <class T>
FLOEDEM_GEOMETRY_INLINE Plane<T> contact_point(typename T::V xi, typename T::V yi,
                                               typename T::V ri, typename T::V reach,
                                               typename T::V d, typename T::V nx,
                                               typename T::V ny) {
    const typename T::V q = ri - T::set1(0.5) * (reach - d);
    return {xi + q * nx, yi + q * ny};
}

}  // namespace floedem
