# The search box of each iteration: the configured box at k = 0, then the previous box shrunk
# around the previous optimum (optimisation.box_centre: optimum) or the best verified cycle so far (incumbent).


rule box:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        unpack(previous_iteration),
    output:
        L.box(),
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        shrink_factor=lambda w: run_cfg(w)["optimisation"]["shrink_factor"],
        objective=objective,
    log:
        L.log("box"),
    script:
        "../scripts/box.py"
