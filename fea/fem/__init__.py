"""The coupled diffusion-deformation finite-element solver: mesh, elements, gel material, assembly, Newton, stepping.

Imports only :mod:`fea.core`; the plants in :mod:`fea.plants` build problems from it.
"""
