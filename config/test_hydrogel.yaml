# The tiny test config on the finite-element plant:
#   snakemake --workflow-profile workflow/profiles/default --configfile config/test.yaml config/test_hydrogel.yaml
# A coarse bilayer (2 x (1 + 1) elements, seconds per simulation). Its body is held at mid-length,
# so it bends but never moves (dx = 0): this checks that the FE plant runs through every step of
# the workflow, not the optimum. The hydrogel section is generated from
# fea.plants.hydrogel.HydrogelSettings (`python -m analysis schema` lists every key).
plant: hydrogel
hydrogel:
  problem: bilayer
  nx: 2
  ny_active: 1
  ny_passive: 1
