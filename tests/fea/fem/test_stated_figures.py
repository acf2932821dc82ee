"""The floor's figures stated in docs/crawler.md, recomputed from the code's contact and friction laws.

Each figure is read from the page and must equal, at the precision it is stated with, what the law gives:
a test that fails when the law's defaults or the page drift apart.
"""

import re
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fea.fem.friction import FloorContact, friction_resistance, normal_traction
from fea.plants.crawler import CrawlerSettings

PAGE = (Path(__file__).resolve().parents[3] / "docs" / "crawler.md").read_text()


def _stated(pattern: str) -> str:
    match = re.search(pattern, " ".join(PAGE.split()))
    assert match, f"docs/crawler.md no longer states {pattern!r}"
    return match.group(1)


def test_the_flat_penetration_under_the_weight_is_as_stated():
    stated = _stated(r"so penetration is ([0-9.]+) nm where the body lies flat")
    settings = CrawlerSettings()
    contact = settings.contact()
    # lying flat, bilayer A (325 um thick) presses on the floor with its own weight per unit area
    thickness = settings.passive_A_m + settings.active_A_m
    pressure = settings.net_density_kg_m3 * 9.81 * thickness
    gap = brentq(lambda y: normal_traction(contact, np.array([y]))[0][0] - pressure, -1e-6, 1e-6, xtol=1e-16)
    assert f"{-gap * 1e9:.{len(stated.split('.')[-1])}f}" == stated, (gap, stated)
    assert _stated(r"The weight is ([0-9.]+) Pa on a") == f"{pressure:.1f}"
    assert _stated(r"Pa on a ([0-9]+) um bilayer") == f"{thickness * 1e6:.0f}"


def test_the_sliding_drag_term_at_the_crawl_speed_is_as_stated():
    stated = _stated(r"this sliding-drag term is (1e-[0-9]+) of `mu_k p`")
    contact = FloorContact()
    p, dt, speed = 1.0, 1800.0, 1e-9  # Pa, the largest step (s), the crawl's speed (m/s)
    # the elastic slip whose return mapping moves the anchor at the crawl's speed
    e = brentq(lambda e: friction_resistance(contact, np.array([p]), np.array([e]), dt)[3][0] - speed * dt,
               contact.stick_slip_m * 1.2, contact.stick_slip_m * 100, xtol=1e-20)
    tau = friction_resistance(contact, np.array([p]), np.array([e]), dt)[0][0]
    excess = tau / (contact.friction_coefficient * p) - 1
    assert f"{excess:.0e}".replace("e-0", "e-") == stated, (excess, stated)
