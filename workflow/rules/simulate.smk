# One job per simulation: (sampled simulations: write the schedule,) simulate through the
# package CLI and the shared cache, extract the features. Three cheap steps in one job and
# one Python process (python -m analysis simulation-job) keep a fully cached rerun fast
# and the console short.
# The run's plant settings file, which every simulation reads, is written here too.


rule plant_settings:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    output:
        L.plant_settings,
    params:
        plant=lambda w: run_cfg(w)["plant"],
        settings=lambda w: run_cfg(w)[run_cfg(w)["plant"]],
    log:
        L.log("plant_settings", None),
    script:
        "../scripts/plant_settings.py"


rule simulate:
    input:
        samples=L.samples(),
        settings=L.plant_settings,
    output:
        schedule=L.schedule(),
        record=L.record(),
        note=L.note(),
        features=L.features(),
    wildcard_constraints:
        sim="(train|test)[0-9]+",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
        features=_features_cmd,
        limits=_limits_cmd,
    log:
        L.log("simulate_{sim}"),
    threads: 1
    resources:
        mem_mb=500,
    shell:
        _simulate_cmd("{output.schedule:q}", samples="{input.samples:q}")


rule simulate_check:
    input:
        schedule=L.schedule(),
        settings=L.plant_settings,
    output:
        record=L.record(),
        note=L.note(),
        features=L.features(),
    wildcard_constraints:
        sim="optimum|centre|acq[0-9]+",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
        features=_features_cmd,
        limits=_limits_cmd,
    log:
        L.log("simulate_{sim}"),
    threads: 1
    resources:
        mem_mb=500,
    shell:
        _simulate_cmd("{input.schedule:q}")
