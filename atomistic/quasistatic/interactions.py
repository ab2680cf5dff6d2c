"""The force field of a quasi-static run: the intralayer potential and Kolmogorov-Crespi between the layers.

Potentials (pair_style hybrid/overlay):
  * inside the ribbon: REBO (default), AIREBO or Tersoff; the substrate's type is mapped
    to NULL, so the rigid substrate has no intralayer energy at all;
  * between the layers: kolmogorov/crespi/full (CC.KC-full default; edge H atoms stay out of it
    unless ``Interactions.hydrogen_interlayer``, which needs CH_taper.KC / CH.KC), which acts only
    between different molecule IDs (ribbon 1,
    substrate 2).  Substrate-substrate pairs are excluded from the neighbour lists
    (``neigh_modify exclude molecule/intra``): they carry no energy, and the substrate's
    KC normals -- computed from no neighbours -- are then exactly +z, which is the
    normal of the flat rigid sheet anyway.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gnrvdw.units import ANGSTROM_PER_NM

from ..errors import AtomisticSetupError
from ..lammps_loader import potential_file
from ..session import INTRALAYER_POTENTIALS, kc_pair_style

#: name -> (pair style with its arguments, default potential file, elements it has)
INTRALAYER = {k: v[:3] for k, v in INTRALAYER_POTENTIALS.items()}


def _kc_elements(path: Path) -> set[tuple[str, str]]:
    pairs = set()
    for line in path.read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) >= 12:
            pairs.add((words[0], words[1]))
    return pairs


@dataclass(frozen=True)
class Interactions:
    """The force field.  cutoff_nm is the KC cutoff; taper switches on its Tap(r) smoothing.

    The taper is ON by default (LAMMPS's default is off).  Without it the KC energy jumps by
    A (z0/Rcut)^6 ~ 1e-6 eV wherever a pair crosses the cutoff; conjugate gradients then stall
    at largest forces of ~1e-3 eV/A ("linesearch alpha is zero"; ``pair_modify shift`` does not
    help, KC/full has no energy offset), the stall point depends on round-off, and a resumed or
    re-ordered run lands on a different state (reaction forces differ by ~5 % in a tiny slide).
    With the taper CG reaches 1e-5 eV/A and runs are reproducible to 1e-6 nN.  The price:
    LAMMPS's Tap(r/Rcut) is a 7th-order polynomial over the whole range (0.5 at Rcut/2), which
    weakens the adhesion of a flat ribbon by ~15 % at Rcut = 1.6 nm (36.7 vs 43.0 meV/atom for a
    2.5 x 0.8 nm ribbon, against the paper's epsilon0 = 41.1 meV/atom, Sec. 2.1/Appendix) while
    the AA-AB corrugation changes by only ~4 %; the loss falls roughly as Rcut^-4 (a larger
    cutoff_nm recovers it at a cost ~Rcut^2).  The paper smooths its own cutoff over the last
    2 A only (Eq. A4), which KC/full does not offer.  The equilibrium spacing is recomputed for
    the options in use (:func:`kc_equilibrium_spacing_nm`).
    """

    intralayer: str = "rebo"
    interlayer_file: str = "CC.KC-full"
    cutoff_nm: float = 1.6
    taper: bool = True
    intralayer_file: str | None = None      # None: the default file of the intralayer style
    exclude_substrate_pairs: bool = True
    #: whether edge H atoms take part in the interlayer KC (needs C-H rows: CH_taper.KC, CH.KC).  Off by
    #: default: KC's repulsion acts only along the layer normals, C exp(-lambda (r - z0)) with a tiny isotropic
    #: C (8.8e-5 meV for C-H in CH_taper.KC), so an edge H that tilts down over a hollow site feels almost only
    #: the -A (z0/r)^6 attraction and falls into the substrate: in an unconstrained 20 nm zigzag slide an H came
    #: within 1.9 A of substrate atoms and the minimiser could not converge.  With it off the H atoms only
    #: passivate the edges (REBO), which removes the bare edges' stress, and the interface is C-C KC, the
    #: continuum model's (per-carbon) interface.
    hydrogen_interlayer: bool = False

    def __post_init__(self):
        if self.intralayer not in INTRALAYER:
            raise AtomisticSetupError(f"intralayer = {self.intralayer!r}: allowed {', '.join(map(repr, INTRALAYER))}")
        if not (isinstance(self.cutoff_nm, (int, float)) and 0.5 <= self.cutoff_nm <= 5.0):
            raise AtomisticSetupError(f"cutoff_nm = {self.cutoff_nm!r}: must be in [0.5, 5] nm")

    def files(self) -> tuple[Path, Path]:
        """(intralayer file, interlayer file), resolved; a missing file is an AtomisticSetupError."""
        out = []
        for key, name in (("intralayer_file", self.intralayer_file or INTRALAYER[self.intralayer][1]),
                          ("interlayer_file", self.interlayer_file)):
            try:
                out.append(potential_file(name))
            except FileNotFoundError as exc:
                raise AtomisticSetupError(f"{key} = {name!r}: {exc}") from None
        return out[0], out[1]

    def pair_commands(self, has_hydrogen: bool) -> list[str]:
        intra_file, kc_file = self.files()
        style, _, elements = INTRALAYER[self.intralayer]
        kc_pairs = _kc_elements(kc_file)
        if ("C", "C") not in kc_pairs:
            raise AtomisticSetupError(f"interlayer_file = {self.interlayer_file!r}: has no C-C parameters")
        kc_h = has_hydrogen and self.hydrogen_interlayer
        if has_hydrogen:
            if "H" not in elements:
                raise AtomisticSetupError(f"intralayer = {self.intralayer!r} has no hydrogen parameters; "
                                          "use edges = 'bare' or intralayer = 'rebo'/'airebo'")
            if kc_h and ("C", "H") not in kc_pairs:
                raise AtomisticSetupError(f"interlayer_file = {self.interlayer_file!r} has no C-H parameters; "
                                          "with hydrogen_interlayer use 'CH_taper.KC' or 'CH.KC'")
        # without H atoms, type 2 is mapped to C: it has no atoms, but every type pair needs a coefficient;
        # H atoms kept out of the interlayer potential are mapped to NULL in its pair_coeff
        h = "H" if has_hydrogen else "C"
        h_kc = ("H" if kc_h else "NULL") if has_hydrogen else "C"
        name = style.split()[0]
        return [f"pair_style hybrid/overlay {style} {kc_pair_style(self.cutoff_nm * ANGSTROM_PER_NM, self.taper)}",
                f"pair_coeff * * {name} {intra_file} C {h} NULL",
                f"pair_coeff * * kolmogorov/crespi/full {kc_file} C {h_kc} C"] \
            + (["pair_coeff 2 3 none"] if h_kc == "NULL" else [])    # ribbon H - substrate: no sub-style acts

    def intralayer_commands(self, has_hydrogen: bool) -> list[str]:
        """The intralayer potential alone (the substrate is an external field, ``substrate_field``)."""
        intra_file, _ = self.files()
        style, _, elements = INTRALAYER[self.intralayer]
        if has_hydrogen and "H" not in elements:
            raise AtomisticSetupError(f"intralayer = {self.intralayer!r} has no hydrogen parameters; "
                                      "use edges = 'bare' or intralayer = 'rebo'/'airebo'")
        if has_hydrogen and self.hydrogen_interlayer:
            raise AtomisticSetupError("hydrogen_interlayer needs the explicit substrate: the substrate field acts "
                                      "on carbons only")
        h = "H" if has_hydrogen else "C"
        # substrate atoms (type 3), if any are kept, interact with nothing
        return [f"pair_style hybrid/overlay {style}", f"pair_coeff * * {style.split()[0]} {intra_file} C {h} NULL",
                "pair_coeff * 3 none"]
