# Features (shape, pose, body velocity, phase) of every simulation.


rule features:
    input:
        "results/{run}/iter{iter}/records/{sim}.h5",
    output:
        "results/{run}/iter{iter}/features/{sim}.h5",
    params:
        python=PYTHON,
        warmup=lambda w: run_cfg(w)["sampling"]["warmup_cycles"],
        f=lambda w: run_cfg(w)["features"],
    log:
        "logs/{run}/iter{iter}/features_{sim}.log",
    shell:
        "{params.python:q} -m analysis features --record {input:q} --out {output:q} --sim-id {wildcards.sim}"
        " --warmup-cycles {params.warmup} --cutoff-harmonics {params.f[cutoff_harmonics]}"
        " --filter-order {params.f[filter_order]} --phase {params.f[phase]}"
        " --phaser-order {params.f[phaser_order]} 2> {log:q}"
