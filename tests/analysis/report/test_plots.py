"""The figures of a run: units on every axis, legends off the data, optima on the range's edge drawn whole."""

import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from summary_example import FULL_RANGES, example_summary, typed

from analysis.report import plots
from analysis.cycle.waveforms import build_schedule

REPO = Path(__file__).resolve().parents[3]
UNIT = re.compile(r"\((?:°C|h|rad|rad/s|dimensionless|% body length|m/s and rad/s)\)$")


def _per_phase(scale: float) -> dict:
    c = ((np.arange(12) + 0.5) * 2 * np.pi / 12).tolist()
    return {"phase_bin_centres_rad": c, "r_dot_model": [scale * 1e-5] * 12, "r_dot_baseline": [scale * 1e-4] * 12,
            "xi_model": [scale * 2e-6] * 12, "xi_baseline": [scale * 3e-5] * 12}


def _drawn(fig):
    """Draw a closed figure again on an Agg canvas; return the renderer (for pixel extents)."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    return renderer


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("plots")


@pytest.fixture(scope="module")
def figures(out_dir):
    """Every figure, drawn once for the module from small synthetic inputs."""
    tmp_path = out_dir
    rng = np.random.default_rng(1)
    perturbed_schedule = build_schedule(np.column_stack([rng.uniform(20, 41, 4), rng.uniform(45, 65, 4),
                                                         rng.uniform(2, 8, 4), rng.uniform(1 / 32, 1, 4)]),
                                        "symmetric", 50.0)
    nominal_schedule = build_schedule([[30.0, 55.0, 5.0, 0.5]] * 4, "symmetric", 50.0)
    angle = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    cycle = np.column_stack([0.3 * np.cos(angle), 0.2 * np.sin(angle)])
    tubes = [(k, cycle + 0.02 * rng.standard_normal((50, 2)), cycle) for k in range(4)]
    summary = typed(example_summary())
    return {
        "cycles": plots.plot_cycles({"perturbed": perturbed_schedule, "optimum": nominal_schedule},
                                    tmp_path / "cycles.png"),
        "tube": plots.plot_tube(tubes, ("alpha_1", "alpha_2"), tmp_path / "tube.png"),
        "phase_error": plots.plot_phase_error([(k, _per_phase(1 + k)) for k in range(3)],
                                              tmp_path / "phase_error.png"),
        "displacement": plots.plot_displacement(summary, tmp_path / "displacement.png"),
        "box_and_optimum": plots.plot_box_and_optimum(summary, FULL_RANGES, tmp_path / "box_and_optimum.png"),
    }


def test_every_figure_is_written(figures, out_dir):
    assert set(figures) == set(plots.PLOT_NAMES)
    for name in plots.PLOT_NAMES:
        assert (out_dir / f"{name}.png").stat().st_size > 5000


def test_every_y_axis_and_every_non_count_x_axis_has_a_unit(figures):
    for name, fig in figures.items():
        for ax in fig.axes:
            assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
            assert ax.get_xlabel() == "iteration" or UNIT.search(ax.get_xlabel()), (name, ax.get_xlabel())


def test_temperatures_are_written_in_degrees_celsius(figures):
    assert figures["cycles"].axes[0].get_ylabel() == "bath temperature (°C)"
    labels = [ax.get_ylabel() for ax in figures["box_and_optimum"].axes]
    assert labels == ["T_low (°C)", "T_high (°C)", "t_cycle (h)", "eta_ramp (dimensionless)"]


def test_tube_axes_are_in_radians(figures):
    ax = figures["tube"].axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("alpha_1 (rad)", "alpha_2 (rad)")


@pytest.mark.parametrize("name", plots.PLOT_NAMES)
def test_the_legend_covers_no_axes_and_fits_the_figure(figures, name):
    fig = figures[name]
    renderer = _drawn(fig)
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, name
    for legend in legends:
        box = legend.get_window_extent(renderer)
        frame = fig.bbox
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1, name
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), name


def test_optima_on_the_lower_edge_are_drawn_whole(figures):
    fig = figures["box_and_optimum"]
    renderer = _drawn(fig)
    for ax, name in zip(fig.axes, FULL_RANGES):
        marker = next(line for line in ax.get_lines() if line.get_label() == "optimum")
        radius_px = marker.get_markersize() * fig.dpi / 72 / 2
        frame = ax.get_window_extent(renderer)
        for x, y in ax.transData.transform(np.column_stack(marker.get_data())):
            assert frame.y0 + radius_px <= y <= frame.y1 - radius_px, name
            assert frame.x0 + radius_px <= x <= frame.x1 - radius_px, name


def test_axis_unit_spells_the_stored_units():
    assert [plots.axis_unit(u) for u in ("degC", "1", "rad", "m")] == ["°C", "dimensionless", "rad", "m"]


def test_the_workflow_draws_the_same_figures():
    text = (REPO / "workflow/rules/plots.smk").read_text()
    listed = re.search(r"^PLOTS = \[(.*)\]$", text, flags=re.M).group(1)
    assert tuple(re.findall(r'"(\w+)"', listed)) == plots.PLOT_NAMES
    for name in plots.PLOT_NAMES:
        assert f'{name}=report(L.plot("{name}")' in text and (REPO / f"workflow/report/{name}.rst").exists()


def test_the_workflow_draws_the_crawler_figures_the_step_writes():
    from analysis.pipeline.steps.plots import CRAWLER_FIGURES

    text = (REPO / "workflow/rules/plots.smk").read_text()
    listed = re.search(r"^CRAWLER_FIGURES = \[(.*)\]$", text, flags=re.M).group(1)
    assert tuple(re.findall(r'"(\w+)"', listed)) == CRAWLER_FIGURES
    for name in CRAWLER_FIGURES + ("crawler_animation",):
        assert f'{name}=report(L.plot("{name}"' in text and (REPO / f"workflow/report/{name}.rst").exists()
