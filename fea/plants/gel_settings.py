"""The gel solver's settings shared by every finite-element plant: kinematics, mixing, output grid, time
stepping, diffusivities and the volume viscosity (the hydrogel test problems and the crawler add their bodies)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from fea.core.errors import SettingsError
from fea.core.settings import bounded
from fea.fem import material as gel
from fea.fem.assembly import KINEMATICS, MIXING

__all__ = ["GelSolverSettings"]


@dataclass(frozen=True)
class GelSolverSettings:
    """Material transport, regularisation, kinematics and time stepping of a gel body (SI units).

    Shared by the hydrogel test problems and the crawler.
    """

    kinematics: str = bounded("generalised_plane_strain",
                              doc="generalised_plane_strain (a long strip free in its width) or plane_strain",
                              choices=KINEMATICS)
    mixing: str = bounded("projected", doc="projected (the default, robust to fast heating) or pointwise mixing "
                                           "energy, see fea.fem.assembly.discretise and docs/fea.md",
                          choices=MIXING)
    output_dt_s: float = bounded(120.0, low=0.0, low_open=True, high=1e6,
                                 doc="output grid spacing, s: above 0 (the grid's points are bounded by the schedule's "
                                     "MAX_OUTPUT_POINTS), at most 1e6 s (11.6 days, longer than any cycle)")
    min_dt_fraction: float = bounded(0.25, low=1e-3, high=10.0,
                                     doc="first time step, in units of h^2 / D_c (h: thinnest element): from 1e-3 (a "
                                         "diffusion layer 3 % of an element thick; already at 0.02 mu undershoots by "
                                         "22 %, fea.verify's oscillation check) to 10 (ten diffusion times of the thinnest element: the first step "
                                         "would skip the transient it is there to resolve)")
    time_rtol: float = bounded(1e-2, low=1e-6, high=0.1,
                               doc="local error tolerance per step (of the thinnest layer for displacements, "
                                   "of R T / 100 for mu): from 1e-6 (below Newton's increment tolerance, 1e-5 of an element) "
                                   "to 0.1 (an error of a tenth of a layer per step)")
    max_dt_s: float = bounded(1800.0, low=1.0, high=1e6,
                              doc="largest time step, s: from 1 s (a 200 h cycle in 720,000 steps, days of CPU) to "
                                  "1e6 s (11.6 days, no cap on any cycle)")
    max_dT_K: float = bounded(1.0, low=1e-3, high=10.0,
                              doc="largest bath temperature change per step, K: from 1e-3 K (a 45 K ramp in 45,000 "
                                  "steps) to 10 K (a step across pNIPAM's 8 K wide transition)")
    diffusivity_cold_m2_s: float = bounded(1e-11, low=1e-13, high=1e-7,
                                           doc="pNIPAM solvent diffusivity, cold side, m^2/s: physical gel "
                                               "diffusivities lie in 1e-13..1e-7 m^2/s (water's own is 2.3e-9)")
    diffusivity_hot_m2_s: float = bounded(1e-10, low=1e-13, high=1e-7,
                                          doc="pNIPAM solvent diffusivity, hot side, m^2/s: physical gel "
                                              "diffusivities lie in 1e-13..1e-7 m^2/s (water's own is 2.3e-9)")
    diffusivity_passive_m2_s: float = bounded(gel.PAAM_DIFFUSIVITY_M2_S, low=1e-13, high=1e-7,
                                              doc="pAAm solvent diffusivity (temperature-independent), m^2/s: "
                                                  "physical gel diffusivities lie in 1e-13..1e-7 m^2/s")
    volume_viscosity_Pa_s: float = bounded(1e7, low=0.0, high=1e9,
                                           doc="volumetric network viscosity of both gels, Pa s (regularises fast "
                                               "heating, see docs/fea.md): 0 (none) to 1e9 (the network then "
                                               "creeps over days, slower than any cycle)")

    def layers(self) -> tuple:
        """(passive, active) gel layers with this run's diffusivities and viscosity."""
        D = {"D_cold_m2_s": self.diffusivity_cold_m2_s, "D_hot_m2_s": self.diffusivity_hot_m2_s}
        D_passive = {"D_cold_m2_s": self.diffusivity_passive_m2_s, "D_hot_m2_s": self.diffusivity_passive_m2_s}
        eta = {"volume_viscosity_Pa_s": self.volume_viscosity_Pa_s}
        return replace(gel.PAAM, **D_passive, **eta), replace(gel.PNIPAM, **D, **eta)

    def check_solver_settings(self, plant: str) -> None:
        """Named errors for string settings outside their choices (direct construction skips the mapping check)."""
        if self.mixing not in MIXING:
            raise SettingsError(f"{plant} setting 'mixing' = {self.mixing!r}; expected one of {list(MIXING)}")
        if self.kinematics not in KINEMATICS:
            raise SettingsError(f"{plant} setting 'kinematics' = {self.kinematics!r}; "
                                f"expected one of {list(KINEMATICS)}")
