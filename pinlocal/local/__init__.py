"""Reduction of the c-space germ to the kernel of J (Lyapunov-Schmidt) and real classification of germs.

Method (documented guarantees)
------------------------------
1. **Log coordinates.**  For each loop the constraint ``f_l(q0 + x) = I`` is
   replaced by ``xi_l(x) = vee(log f_l(q0 + x)) = 0`` (six equations per loop,
   ``log(I + A) = A - A^2/2 + A^3/3 - ...`` with ``A = T_1 + ... + T_K`` the
   engine's Taylor terms, seed eqs. fTaylor, dkf).  ``log`` is a local
   diffeomorphism at ``I``, so ``{xi = 0}`` is ``V`` near ``q0``; the linear
   part of ``xi`` is ``J(q0) x`` exactly (seed eq. J).
2. **Implicit function theorem on truncated power series.**  ``r = rank J``;
   ``r`` independent rows ``c`` and pivot columns ``p`` of ``J`` are chosen
   (exact rref for rational models, QR with column pivoting for floats); the
   ``d = n - r`` free joint coordinates are the parameters, ``x_f = u``.  The
   pivot coordinates ``x_p = w(u)`` solve ``xi_c(x) = 0`` order by order by the
   chord iteration ``x_p <- x_p - J_cp^{-1} xi_c(x(u))`` (one degree gained per
   step; each step runs the engine :func:`pinlocal.expansion.expand` on
   truncated series in ``u``).  ``u -> x(u)`` is the analytic parametrisation of
   the smooth d-manifold ``{xi_c = 0}`` and ``V = x({g = 0})`` near ``q0`` with
   the *bifurcation equations* ``g(u) = xi_rest(x(u))`` (no constant or linear
   terms).  Everything is exact (python-flint ``fmpq_mpoly``) for rational
   models and correct through total degree ``order`` in ``u``.
3. **Real germs** ``{g = 0} subset R^d`` (:func:`germ`): ``d <= 1`` is decided
   directly; ``d = 2`` by the real Newton-Puiseux algorithm with precision
   tracking (every Newton-polygon edge used is certified by the known terms of
   degree ``<= order``; rational tangent data are handled exactly, the rest in
   floating point), each real half-branch of one equation checked against all
   others; equations with a non-vanishing linear part are eliminated first (any
   ``d``); ``d >= 3`` without linear terms: an isolated point is certified when the
   lowest-order forms have no common real zero on the unit sphere (numerical minimisation);
   otherwise the common zeros are searched (multi-start) and, when all are non-degenerate,
   each gives one smooth curve (implicit function theorem after a weighted blow-up), checked
   against all equations; a degenerate tangent direction raises.  A germ that the available order does not determine raises
   :class:`~pinlocal.errors.UnsupportedError` (the caller raises the order).

What is guaranteed, and to which order
--------------------------------------
* ``x(u)`` and ``g(u)`` are the exact Taylor polynomials through degree ``order``
  (exact models; floats: up to the reported tolerance).
* ``d = 0``: isolated, exactly.  ``d = 1``: isolated iff some ``g`` has a non-zero term of
  degree ``<= order`` (rigorous); if all vanish through ``order`` the germ is reported regular
  (``V`` a smooth curve) -- this rests on the order, and :func:`pinlocal.analysis.analyze`
  re-checks it numerically on the true ``V``.  Same for ``d >= 2`` with ``g`` vanishing.
* ``d = 2`` with some ``g != 0``: the real half-branches of the chosen equation are exact
  consequences of its terms of degree ``<= order`` (edges certified, multiplicities exact for
  rational data, clustered with relative distance ``Tolerances.root_cluster`` (1e-5) otherwise);
  membership in the other equations is checked to the available precision (relative
  ``Tolerances.membership``, 1e-7), i.e. a branch that leaves
  another equation only beyond degree ``order`` is not excluded.  Smooth = no fractional
  Puiseux exponent.
* Tangent-cone contact orders (``K^i``, :mod:`pinlocal.cones`): exact for a single
  bifurcation equation, a certified lower bound (realised by an actual arc) otherwise.

Series conventions: the kernel coordinates ``u = x[free]`` are joint displacements; exact
series are ``fmpq_mpoly`` in ``u1..ud``; floating ones :class:`pinlocal.rings.FPoly`.
"""
from __future__ import annotations

from ..rings import FS, QS, FSeriesRing, QSeriesRing, graded_monomials, poly_dict, to_fmpq
from ..tolerances import DEFAULT_TOL, Tolerances
from .germ import germ
from .germ_types import ConeLine, Germ, HalfBranch
from .reduction import Reduction, _log_coordinates, exact_jacobian, lyapunov_schmidt, reduce

__all__ = ["Reduction", "reduce", "lyapunov_schmidt", "Germ", "HalfBranch", "ConeLine", "germ", "DEFAULT_TOL",
           "Tolerances", "exact_jacobian", "QSeriesRing", "FSeriesRing", "to_fmpq", "poly_dict"]
