# Iteration box and sampling plan (each simulation's schedule is written by its simulate job).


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


rule box:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        unpack(previous_iteration),
    output:
        "results/{run}/iter{iter}/box.json",
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        shrink_factor=lambda w: run_cfg(w)["optimisation"]["shrink_factor"],
    log:
        "logs/{run}/iter{iter}/box.log",
    script:
        "../scripts/box.py"


rule sample:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        box="results/{run}/iter{iter}/box.json",
    output:
        "results/{run}/iter{iter}/samples.json",
    params:
        seed=lambda w: run_cfg(w)["seed"],
        sampling=lambda w: run_cfg(w)["sampling"],
        waveform=lambda w: run_cfg(w)["waveform"],
    log:
        "logs/{run}/iter{iter}/sample.log",
    script:
        "../scripts/sample.py"

