"""The refit of the periodic interlayer potential (Eqs 1-4) from Kolmogorov-Crespi, as in the Appendix.

Route of the Appendix (A5-A14):

1. W0(z), W1(z) at each z from the DC atom-monolayer energy at two in-plane
   points (Eq A5): W(0, 0, z) = W0 + 6 W1 (hexagon centre) and
   W(a/sqrt3, 0, z) = W0 (the point where the registry sum of A5 vanishes).
2. Linear least squares of A6 and A7 (W = a/z^4 + b/z^10) over a z-window
   -> a0, b0, a1, b1; then A11-A14 at z0 -> eps0, eps1, beta and
   Gamma0 = eps0 / A0.
3. Independently, a direct fit of A9 (per atom: eps0 [-5/3 s^4 + 2/3 s^10] +
   eps1 [-s^4 + beta s^10] f(ux, uy), s = z0/z) to the DC bilayer energies at
   AA, AB, SP and generic shifts over the window, with z0 free.
4. Residuals; the sensitivity of every number to the window and the weighting;
   alternative W1(z) forms (exponential), with their effect on Gamma0,
   tau_xm (Eq 16) and Fx^max (Eq 22); the spread of (beta-1) eps1 and Gamma0.
5. LAMMPS references beside the DC numbers, and the paper's numbers checked
   against each other and against ours.

Which parameter set goes into ``interface.toml``: the direct A9 fit (z0 free)
over the default window - it is the very function the continuum model uses,
fitted to the quantity it represents (the bilayer energy per atom vs shift and
spacing), and its z0 is the fitted equilibrium spacing, so the continuum ribbon
rests where KC puts it.  The Appendix-route numbers (z0 fixed at the KC z0 as
the paper does) are in fit.json beside it.  With ``harmonics`` set, the n-shell
potential of :mod:`.shells` goes there instead.

Units: Angstrom and meV inside (the Appendix's and LAMMPS metal units), coefficients
a, b in eV A^4 and eV A^10 as in the paper; converted to nm / eV at the edge to
:mod:`gnrvdw.continuum` (InterfaceParams takes meV and nm).

Modules, in the order the fit runs them:

* :mod:`.appendix` -- the small fits of A6, A7 and A9, A11-A14 and the sensitivity to window and weighting;
* :mod:`.shells` -- the n-shell fit of the DC landscape and the choice of the number of shells;
* :mod:`.checks` -- the check quantities of a rigid flat flake (model, DC, LAMMPS) and their table;
* :mod:`.references` -- the paper's Appendix numbers, their self-consistency, and the LAMMPS reference numbers;
* :mod:`.stages` -- the stages of :func:`.driver.fit_interface`, each returning its part of fit.json;
* :mod:`.output` -- fit.json's content, JSON-safe, and the one-line summary;
* :mod:`.plots` -- the three figures;
* :mod:`.driver` -- :func:`~.driver.fit_interface`, the entry point (``gnrvdw fit interface``).
"""
