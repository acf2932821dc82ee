# Iteration box, sampling plan and one schedule per simulation.


rule plant_settings:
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


rule schedule:
    input:
        "results/{run}/iter{iter}/samples.json",
    output:
        "results/{run}/iter{iter}/schedules/{sample}.json",
    params:
        python=PYTHON,
    log:
        "logs/{run}/iter{iter}/schedule_{sample}.log",
    shell:
        "{params.python:q} -m analysis schedule --samples {input:q} --sim {wildcards.sample} --out {output:q} 2> {log:q}"
