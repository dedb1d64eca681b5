"""Symbolic derivation of the real-space radial functions and self terms of the periodic
F/T/S Ewald sum (plugin/src/periodic/kernels_fts.rs; F/T check against kernels.rs).

Units a = 1, 6 pi eta = 1; every function below is multiplied by c = 3/4 in the blocks.
rho is the real part of the split biharmonic generator r, d rho/dr = erfc(xi r);
D = (1/r) d/dr; lap is the radial Laplacian. Run: python3 periodic_fts_kernels.py
(sympy >= 1.12). Prints each function as g (...) + E (...), g = erfc(xi r),
E = exp(-xi^2 r^2)/sqrt(pi), with its xi -> 0 limit (the free-space function).
"""
import sympy as sp

r, xi, k = sp.symbols("r xi k", positive=True)
g, E = sp.symbols("g E")
rho = r * sp.erfc(xi * r) - sp.exp(-(xi**2) * r**2) / (xi * sp.sqrt(sp.pi))


def D(f, n=1):
    for _ in range(n):
        f = sp.diff(f, r) / r
    return f


def lap(f):
    return sp.diff(f, r, 2) + 2 * sp.diff(f, r) / r


L = [rho, sp.simplify(lap(rho))]
L.append(sp.simplify(lap(L[1])))


def show(name, expr):
    form = sp.expand(sp.simplify(expr))
    form = form.subs(sp.erfc(xi * r), g).subs(sp.exp(-(xi**2) * r**2), E * sp.sqrt(sp.pi))
    print(f"{name} = {sp.collect(sp.expand(form), [g, E])}")
    print(f"    xi -> 0: {sp.simplify(sp.limit(expr, xi, 0))}")


def Q(n):  # (1 + lap/3): U <- F
    return L[n] + L[n + 1] / 3


def P(n):  # (1 + 4 lap/15): U <- Sig, E <- F
    return L[n] + sp.Rational(4, 15) * L[n + 1]


def M(n):  # (1 + lap/5): E <- Sig
    return L[n] + L[n + 1] / 5


print("F/T (kernels.rs):")
show("A_I", Q(1) - D(Q(0)))
show("A_ee", -(r**2) * D(Q(0), 2))
print("F/T/S (kernels_fts.rs):")
show("u_q", r**3 * D(P(0), 3))
show("u_b", r * (2 * D(P(0), 2) - D(P(1))))
show("h", -r**2 * D(L[1], 2) / 2)
show("m_d", 2 * D(M(0), 2) - D(M(1)))
show("m_b", r**2 * (4 * D(M(0), 3) - D(M(1), 2)))
show("m_q", r**4 * D(M(0), 4))

# Wave part at r = 0 (continuous inverse transform), c = 3/4.
phi = (1 + k**2 / (4 * xi**2)) * sp.exp(-(k**2) / (4 * xi**2))
c = sp.Rational(3, 4)
shell = 4 * sp.pi / (2 * sp.pi) ** 3  # d^3k/(2 pi)^3 over directions
uf = c * sp.Rational(2, 3) * shell * sp.integrate(8 * sp.pi * (1 - k**2 / 3) * phi, (k, 0, sp.oo))
es = c * sp.Rational(1, 5) * shell * sp.integrate(k**2 * 8 * sp.pi * (1 - k**2 / 5) * phi, (k, 0, sp.oo))
print("self U <- F:", sp.simplify(uf))
print("self E <- Sig:", sp.expand(sp.simplify(es)))
