# The sampling plan of each iteration: every simulation's cycle parameters (samples.json).


rule sample:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        box=L.box(),
    output:
        L.samples(),
    params:
        seed=lambda w: run_cfg(w)["seed"],
        sampling=lambda w: run_cfg(w)["sampling"],
        waveform=lambda w: run_cfg(w)["waveform"],
    log:
        L.log("sample"),
    script:
        "../scripts/sample.py"
