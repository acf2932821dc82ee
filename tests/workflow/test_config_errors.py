"""Bad configs stop snakemake before any job, on one line naming the key."""

import subprocess
import sys
from pathlib import Path

import pytest

from analysis.pipeline.config import ConfigError, load_config_files, resolve_runs

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.workflow


# Through Snakemake: schema errors and semantic checks (the Snakefile's resolve_runs).
@pytest.mark.parametrize(
    "text, message",
    [
        ("optimisation:\n  lambda_percent_per_h: .nan\n",
         "config error: config key 'optimisation.lambda_percent_per_h' = nan is not finite"),
        ("sampling:\n  stop_at_gamma: 0.5\n",
         "config error: runs.main: config key 'sampling.stop_at_gamma' = 0.5 gates sampling on the online Gamma"),
        # JSON Schema's integer takes 2.0; the Snakefile's resolve_runs does not (and snakemake's own
        # validate() is not called, so nothing else would check it)
        ("sampling:\n  train_simulations: 2.0\n",
         "config error: config key 'sampling.train_simulations': 2.0 is not of type 'integer'"),
        ("plant: crawler\ncrawler:\n  elements_per_layer: 64\n",
         "config error: runs.main: crawler: crawler settings 'element_length_m' = 0.0001, 'elements_per_layer' = 64"),
    ],
)
def test_snakemake_stops_on_one_line(workdir, text, message):
    (workdir / "bad.yaml").write_text(text)
    out = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile", "config/test.yaml", "bad.yaml"],
                         cwd=workdir, capture_output=True, text=True)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if "config error:" in line]
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr and 'File "' not in out.stderr
    assert not (workdir / "results").exists()


# The others reach the Snakefile's resolve_runs on the merged files; in process (a Snakemake start costs 5-15 s).
@pytest.mark.parametrize(
    "text, message",
    [
        ("swimmer:\n  output_dt_s: 7200\n", "model.limit_cycle_order = 10 needs at least 2 * 10 + 1 = 21 samples"),
        ("features:\n  cutoff_harmonics: 1.0e6\n", "'1.0e6' is a string in YAML 1.1; write 1.0e+6"),
        ("model:\n  estimator: kalman\n", "config key 'model.estimator': 'kalman' is not one of"),
        ("model:\n  estimator: rls\n  lambda_rls: 1.2\n",
         "config key 'model.lambda_rls': 1.2 is greater than the maximum of 1"),
        ("sampling:\n  trian_simulations: 3\n", "unknown config key 'sampling.trian_simulations'"),
        ("seed: many\n", "config key 'seed': 'many' is not of type 'integer'"),
        ("waveform:\n  initial_box:\n    T_high: [40, 50]\n", "initial_box for T_high is [40.0, 50.0], outside"),
        ("optimisation:\n  lambda_percent_per_h: -1\n", "'optimisation.lambda_percent_per_h': -1 is less than"),
        ("optimisation:\n  iterations: 0\n", "'optimisation.iterations': 0 is less than the minimum of 1"),
        ("optimisation:\n  shrink_factor: 1.5\n", "'optimisation.shrink_factor': 1.5 is greater than or equal"),
        ("seed: 5.0\n", "config key 'seed': 5.0 is not of type 'integer' (a float; write 5, without a decimal point)"),
        ("features:\n  cutoff_harmonics: 1.0e-9\n", "'features.cutoff_harmonics': 1e-09 is less than the minimum of 1"),
        ("plant: hydrogel\nhydrogel:\n  nx: 4096\n", "estimated 167,960 DOF"),
        ("limits:\n  max_dofs: 1.0e+5\n", "'limits.max_dofs': 100000.0 is not of type 'integer'"),
    ],
)
def test_bad_configs_on_the_test_config_give_one_line(tmp_path, text, message):
    (tmp_path / "bad.yaml").write_text(text)
    config = load_config_files([REPO / "config/config.yaml", REPO / "config/test.yaml", tmp_path / "bad.yaml"])
    with pytest.raises(ConfigError) as info:
        resolve_runs(config)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_failing_job_names_its_rule_log_and_error(workdir):
    # the quiet profile hides Snakemake's "Error in rule" block; common.smk's JobErrorLines prints its gist
    (workdir / "afile").write_text("not a folder\n")
    (workdir / "bad.yaml").write_text("cache_dir: afile/cache\n")  # valid config, every simulation exits 2
    out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                          "--configfile", "config/test.yaml", "bad.yaml"], cwd=workdir, capture_output=True,
                         text=True)
    assert out.returncode != 0
    lines = out.stderr.splitlines()
    errors = [i for i, line in enumerate(lines) if line.startswith("Error in rule ")]
    assert errors, out.stderr
    i = errors[0]
    assert lines[i].startswith(("Error in rule simulate (jobid ", "Error in rule simulate_check (jobid ")), lines[i]
    assert lines[i].endswith((".json", ".h5")), lines[i]
    assert lines[i + 1].startswith("    log: logs/main/iter0/") and "simulate_" in lines[i + 1], lines[i + 1]
    assert "/simulate_" in lines[i + 2] and lines[i + 2].endswith(".log, last lines:"), lines[i + 2]
    assert "ERROR fea: bad input: --cache afile/cache: afile is a file, not a folder" in lines[i + 3], lines[i + 3]
    # every failed simulation gets its block, and nothing after the simulations ran
    assert len(errors) == sum("CalledProcessError" in line for line in lines)
    assert not (workdir / "results/main/iter0/model.h5").exists()


@pytest.mark.parametrize("content, last_line", [
    (None, "No such file or directory: 'missing.yaml'"),
    (b"\x7fELF\x02\x01\x01\x00\xd0\xff\x00\x80\x81", "UnicodeDecodeError: 'utf-8' codec can't decode byte"),
])
def test_an_unreadable_configfile_ends_snakemake_before_the_snakefile(workdir, content, last_line):
    # Snakemake reads --configfile files before it runs the Snakefile, so this stays its own traceback
    # (README, "Config"); `python -m analysis check-config` reports the same file on one line.
    if content is not None:
        (workdir / "missing.yaml").write_bytes(content)
    out = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile", "missing.yaml"], cwd=workdir,
                         capture_output=True, text=True)
    assert out.returncode == 1
    console = (out.stdout + out.stderr).strip().splitlines()
    assert console and last_line in console[-1], console
    assert not (workdir / "results").exists()
    check = subprocess.run([sys.executable, "-m", "analysis", "check-config", "config/config.yaml", "missing.yaml"],
                           cwd=workdir, capture_output=True, text=True)
    assert check.returncode == 2
    assert len(check.stderr.strip().splitlines()) == 1 and "missing.yaml" in check.stderr, check.stderr
