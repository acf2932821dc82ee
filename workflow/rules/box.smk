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
        # only an incumbent-centred box depends on the objective (the best verified F)
        objective=lambda w: (objective(w) if int(w.iter) > 0 and run_cfg(w)["optimisation"]["box_centre"] == "incumbent"
                             else None),
    log:
        L.log("box"),
    script:
        "../scripts/box.py"
