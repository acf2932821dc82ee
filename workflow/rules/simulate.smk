# One job per simulation: (sampled simulations: write the schedule,) simulate through the
# package CLI and the shared cache, extract the features. Three cheap steps in one job and
# one Python process (python -m analysis simulation-job) keep a fully cached rerun fast
# and the console short.
# The run's plant settings file, which every simulation reads, is written here too.


rule plant_settings:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    output:
        "results/{run}/plant_settings.yaml",
    params:
        plant=lambda w: run_cfg(w)["plant"],
        settings=lambda w: run_cfg(w)[run_cfg(w)["plant"]],
    log:
        "logs/{run}/plant_settings.log",
    script:
        "../scripts/plant_settings.py"


rule simulate:
    input:
        samples="results/{run}/iter{iter}/samples.json",
        settings="results/{run}/plant_settings.yaml",
    output:
        schedule="results/{run}/iter{iter}/schedules/{sim}.json",
        record="results/{run}/iter{iter}/records/{sim}.h5",
        note="results/{run}/iter{iter}/records/{sim}.json",
        features="results/{run}/iter{iter}/features/{sim}.h5",
    wildcard_constraints:
        sim="(train|test)[0-9]+",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
        features=_features_cmd,
        limits=_limits_cmd,
    log:
        "logs/{run}/iter{iter}/simulate_{sim}.log",
    threads: 1
    resources:
        mem_mb=500,
    shell:
        _simulate_cmd("{output.schedule:q}", samples="{input.samples:q}")


rule simulate_check:
    input:
        schedule="results/{run}/iter{iter}/schedules/{sim}.json",
        settings="results/{run}/plant_settings.yaml",
    output:
        record="results/{run}/iter{iter}/records/{sim}.h5",
        note="results/{run}/iter{iter}/records/{sim}.json",
        features="results/{run}/iter{iter}/features/{sim}.h5",
    wildcard_constraints:
        sim="optimum|centre",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
        features=_features_cmd,
        limits=_limits_cmd,
    log:
        "logs/{run}/iter{iter}/simulate_{sim}.log",
    threads: 1
    resources:
        mem_mb=500,
    shell:
        _simulate_cmd("{input.schedule:q}")
