#!/usr/bin/env python3
"""Derivation of the multipole (Galerkin) rung `mp-lK`: the tables of
`plugin/src/multipole/tables.rs`.

Method (see docs/derivations/multipole.md): the force density on each sphere (radius 1)
is expanded in orthonormal real vector spherical harmonics of degree l = 1 .. L,

    A_lm = Y_lm n            (radial)
    B_lm = grad_s Y_lm / sqrt(l(l+1))      (poloidal)
    C_lm = n x grad_s Y_lm / sqrt(l(l+1))  (toroidal),

and the no-slip condition is projected onto the same functions (Galerkin). This is the
induced-force multipole method of Cichocki, Felderhof, Hinsen, Wajnryb & Blawzdziewicz,
J. Chem. Phys. 100, 3780 (1994), truncated at multipole order L (HYDROLIB's l_max = L - 1).
The kernel is 6 pi eta times the Oseen tensor, (3/4)(I/r + r r^T / r^3), so that the
friction comes out in the engine's units (a = 1, 6 pi eta = 1).

* Self blocks: the single-layer operator of one sphere maps each degree to itself; its
  2x2 radial/poloidal block and toroidal eigenvalue are computed here by quadrature of the
  weakly singular integral at the pole (polar coordinates about the singular point make
  the integrand smooth) and checked against the closed forms the code uses.
* Pair blocks in the coaxial frame (source sphere at R z, receiver at the origin): the
  double surface integral of the kernel is a finite Laurent polynomial in 1/R, with powers
  l + l' - 1, l + l' + 1, l + l' + 3 (displacement theorem; the two surface averages add
  the a^2 Laplacian terms of the Faxen laws). It is computed by product Gauss quadrature
  at several R >= 4 (where it converges to round-off), fitted exactly on those powers
  (plus one extra power, which must come out zero), and checked at R = 3 against an
  independent quadrature. Only entries that can be non-zero by axial symmetry are kept.

Usage:  python3 docs/derivations/multipole_propagators.py [--check]  > plugin/src/multipole/tables.rs
Needs numpy and sympy.
"""
import sys
import numpy as np
import sympy as sp

L_MAX = 5  # mp-l4 = multipole order 5
TYPES = "ABC"


def n_basis(L):
    return 3 * L * (L + 2)


def index(l, t, m):
    """Position of (l, type, m) in the per-sphere vector (l-major, then type, then m)."""
    return 3 * (l * l - 1) + t * (2 * l + 1) + (m + l)


# ---------------------------------------------------------------- real spherical harmonics
x, y, z = sp.symbols("x y z", real=True)


def solid_harmonic(l, m):
    """r^l Y_lm as a polynomial: N_lm Q_l^|m| homogenised, times Re/Im (x + i y)^|m|;
    Q_l^m = P_l^m / (1 - z^2)^(m/2) without the Condon-Shortley phase."""
    am = abs(m)
    r2 = x * x + y * y + z * z
    # Q_l^m(z) recurrence, homogenised: q_l = ((2l-1) z q_{l-1} - (l+m-1) r^2 q_{l-2})/(l-m)
    q_prev, q = 0, sp.factorial2(2 * am - 1)
    for ll in range(am + 1, l + 1):
        q_prev, q = q, sp.expand(((2 * ll - 1) * z * q - (ll + am - 1) * r2 * q_prev) / (ll - am))
    norm = sp.sqrt(sp.Rational(2 * l + 1, 4) / sp.pi * sp.factorial(l - am) / sp.factorial(l + am))
    c = sp.expand((x + sp.I * y) ** am)
    if m > 0:
        ang = sp.sqrt(2) * sp.re(c)
    elif m < 0:
        ang = sp.sqrt(2) * sp.im(c)
    else:
        ang = 1
    return sp.expand(norm * q * ang)


def basis_functions(L):
    """Callables f(P) -> (K, 3) for every basis function, P: (K, 3) unit vectors."""
    funcs = []
    for l in range(1, L + 1):
        sols = [solid_harmonic(l, m) for m in range(-l, l + 1)]
        for t in range(3):
            for mi, s in enumerate(sols):
                val = sp.lambdify((x, y, z), s, "numpy")
                grad = [sp.lambdify((x, y, z), sp.diff(s, v), "numpy") for v in (x, y, z)]

                def f(P, val=val, grad=grad, l=l, t=t):
                    X, Y, Z = P[:, 0], P[:, 1], P[:, 2]
                    Yv = np.broadcast_to(val(X, Y, Z), X.shape)
                    g = np.stack([np.broadcast_to(gf(X, Y, Z), X.shape) for gf in grad], 1)
                    gs = g - l * Yv[:, None] * P  # surface gradient on r = 1
                    if t == 0:
                        return Yv[:, None] * P
                    if t == 1:
                        return gs / np.sqrt(l * (l + 1))
                    return np.cross(P, gs) / np.sqrt(l * (l + 1))

                funcs.append(f)
    return funcs


def sphere_rule(n_theta, n_phi):
    """Gauss-Legendre in cos(theta) times the trapezoid rule in phi: points and weights."""
    u, w = np.polynomial.legendre.leggauss(n_theta)
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    U, PHI = np.meshgrid(u, phi, indexing="ij")
    s = np.sqrt(1 - U**2)
    P = np.stack([(s * np.cos(PHI)).ravel(), (s * np.sin(PHI)).ravel(), U.ravel()], 1)
    W = (np.repeat(w, n_phi) * 2 * np.pi / n_phi)
    return P, W


def basis_matrix(funcs, P, W):
    """(3K, nb) matrix of weight * basis values, rows point-major (k, component)."""
    cols = [f(P) * W[:, None] for f in funcs]
    return np.stack([c.reshape(-1) for c in cols], 1)


def kernel(D):
    """(3/4)(I/r + r r^T/r^3) for displacements D (K1, K2, 3) -> (3K1, 3K2)."""
    r = np.linalg.norm(D, axis=-1)
    G = (np.eye(3) / r[..., None, None] + D[..., :, None] * D[..., None, :] / r[..., None, None] ** 3)
    G *= 0.75
    K1, K2 = r.shape
    return G.transpose(0, 2, 1, 3).reshape(3 * K1, 3 * K2)


def pair_block(funcs, R, n_theta, n_phi, chunk=512):
    """Galerkin block <psi_receiver, kernel psi_source> with the source sphere at R z."""
    P, W = sphere_rule(n_theta, n_phi)
    B = basis_matrix(funcs, P, W)
    out = np.zeros((B.shape[1], B.shape[1]))
    src = P + np.array([0.0, 0.0, R])
    for a in range(0, len(P), chunk):
        D = P[a:a + chunk, None, :] - src[None, :, :]
        out += B[3 * a:3 * (a + chunk)].T @ (kernel(D) @ B)
    return out


# ---------------------------------------------------------------- self blocks
def self_coefficients(L, n=80):
    """Per degree: (s_AA, s_AB, s_BB, s_CC), the single-layer operator of the kernel on the
    unit sphere in the orthonormal basis, from (S psi)(z) by quadrature about the pole."""
    th, wt = np.polynomial.legendre.leggauss(n)
    th = 0.5 * np.pi * (th + 1)
    wt = 0.5 * np.pi * wt
    nphi = 4 * L + 8
    phi = 2 * np.pi * np.arange(nphi) / nphi
    TH, PH = np.meshgrid(th, phi, indexing="ij")
    M = np.stack([(np.sin(TH) * np.cos(PH)).ravel(), (np.sin(TH) * np.sin(PH)).ravel(), np.cos(TH).ravel()], 1)
    Wm = (np.repeat(wt, nphi) * np.sin(TH).ravel() * 2 * np.pi / nphi)
    pole = np.array([[0.0, 0.0, 1.0]])
    D = pole[:, None, :] - M[None, :, :]
    G = kernel(D)  # (3, 3K)
    funcs = basis_functions(L)
    result = []
    for l in range(1, L + 1):
        def apply(t, m):
            f = funcs[index(l, t, m)]
            return G @ (f(M) * Wm[:, None]).reshape(-1)

        def at_pole(t, m):
            return funcs[index(l, t, m)](pole)[0]

        s_aa = apply(0, 0) @ at_pole(0, 0) / (at_pole(0, 0) @ at_pole(0, 0))
        s_ab = apply(1, 0) @ at_pole(0, 0) / (at_pole(0, 0) @ at_pole(0, 0))
        s_bb = apply(1, 1) @ at_pole(1, 1) / (at_pole(1, 1) @ at_pole(1, 1))
        s_ba = apply(0, 1) @ at_pole(1, 1) / (at_pole(1, 1) @ at_pole(1, 1))
        s_cc = apply(2, 1) @ at_pole(2, 1) / (at_pole(2, 1) @ at_pole(2, 1))
        assert abs(s_ab - s_ba) < 1e-12, (l, s_ab, s_ba)
        result.append((s_aa, s_ab, s_bb, s_cc))
    return result


def self_closed_form(l):
    """The closed forms the code uses (recognised from `self_coefficients`):
    s_AA = 12 pi l(l+1) / q, s_AB = 18 pi sqrt(l(l+1)) / q, s_BB = 6 pi (2l(l+1) + 3) / q,
    s_CC = 6 pi / (2l + 1), with q = (2l - 1)(2l + 1)(2l + 3)."""
    q = (2 * l - 1) * (2 * l + 1) * (2 * l + 3)
    ll = l * (l + 1)
    return (12 * np.pi * ll / q, 18 * np.pi * np.sqrt(ll) / q, 6 * np.pi * (2 * ll + 3) / q,
            6 * np.pi / (2 * l + 1))


# ---------------------------------------------------------------- coaxial pair blocks
def leading_power(l1, t1, l2, t2):
    """Lowest power of 1/R: l + l' - 1, one higher when exactly one of the two functions is
    toroidal (parity)."""
    return l1 + l2 - 1 + ((t1 == 2) != (t2 == 2))


def coaxial_terms(L, radii=(4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0, 10.0, 12.0), quad=(34, 68)):
    """Fits every axially allowed entry on R^-p, R^-(p+2), R^-(p+4); the third must vanish
    (the kernel is biharmonic, so each surface average contributes only the kernel and its
    Laplacian, and the Laplacian of the Laplacian is zero): returns (row, col, p, c0, c2)
    refitted on the first two powers, the worst residual and the largest third-power term
    at contact (R = 2), both relative to the entry's largest value."""
    funcs = basis_functions(L)
    blocks = np.array([pair_block(funcs, R, *quad) for R in radii])
    labels = [(l, t, m) for l in range(1, L + 1) for t in range(3) for m in range(-l, l + 1)]
    terms = []
    worst_residual = 0.0
    worst_third = 0.0
    for a, (l1, t1, m1) in enumerate(labels):
        for b, (l2, t2, m2) in enumerate(labels):
            if abs(m1) != abs(m2):
                continue  # azimuthal symmetry
            p = leading_power(l1, t1, l2, t2)
            vals = blocks[:, a, b]
            size = np.max(np.abs(vals))
            if size < 1e-13:
                continue
            A3 = np.array([[R ** (-p - 2 * k) for k in range(3)] for R in radii])
            c3, *_ = np.linalg.lstsq(A3, vals, rcond=None)
            worst_third = max(worst_third, abs(c3[2]) * 2.0 ** (-p - 4) / (size * 4.0 ** p))
            A2 = A3[:, :2]
            c2, *_ = np.linalg.lstsq(A2, vals, rcond=None)
            worst_residual = max(worst_residual, np.max(np.abs(A2 @ c2 - vals)) / size)
            terms.append((a, b, p, c2[0], c2[1]))
    return terms, worst_residual, worst_third, labels


def evaluate(terms, nb, R):
    M = np.zeros((nb, nb))
    for a, b, p, c0, c2 in terms:
        M[a, b] = c0 * R ** (-p) + c2 * R ** (-p - 2)
    return M


def main():
    check = "--check" in sys.argv
    L = L_MAX
    selfc = self_coefficients(L)
    for l, s in enumerate(selfc, start=1):
        err = np.max(np.abs(np.array(s) - self_closed_form(l)))
        assert err < 1e-12, (l, s, self_closed_form(l))
    sys.stderr.write(f"self blocks: quadrature equals the closed forms to 1e-12 for l = 1 .. {L}\n")
    terms, resid, third, labels = coaxial_terms(L)
    nb = n_basis(L)
    sys.stderr.write(f"two-power fit residual {resid:.1e} (relative); third power at contact, "
                     f"relative to the entry scaled to R = 2: {third:.1e}; {len(terms)} entries\n")
    assert resid < 1e-9 and third < 1e-9
    # Independent check at R = 3 with a finer rule.
    funcs = basis_functions(L)
    direct = pair_block(funcs, 3.0, 56, 112)
    err = np.max(np.abs(direct - evaluate(terms, nb, 3.0))) / np.max(np.abs(direct))
    sys.stderr.write(f"R = 3: fitted table against direct quadrature (56 x 112): {err:.2e}\n")
    assert err < 1e-10
    if check:
        return
    out = sys.stdout
    out.write("//! Generated by `docs/derivations/multipole_propagators.py`; do not edit.\n")
    out.write("//! Kernel `(3/4)(I/r + r r^T/r^3)` (6 pi eta times Oseen), unit spheres, orthonormal\n")
    out.write("//! real vector spherical harmonics (see `super::basis`).\n\n")
    out.write(f"/// Largest multipole order the tables hold.\npub const MAX_ORDER: usize = {L};\n\n")
    out.write("/// Coaxial pair block (source at `R z`, receiver at the origin): `(row, column, p, c0, c2)`,\n")
    out.write("/// the entry `M[row][column] = c0 R^-p + c2 R^-(p+2)`, indices in the order of\n")
    out.write("/// `super::basis::index`; entries not listed vanish by axial symmetry.\n")
    out.write(f"pub static COAXIAL: [(u16, u16, u8, f64, f64); {len(terms)}] = [\n")
    for a, b, p, c0, c2 in terms:
        out.write(f"    ({a}, {b}, {p}, {float(c0)!r}, {float(c2)!r}),\n")
    out.write("];\n")


if __name__ == "__main__":
    main()
