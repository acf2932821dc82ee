# Optimise the cycle on each iteration's model inside its box.


rule optimise:
    input:
        model=L.model(),
        box=L.box(),
        train=trained_features,
        test=test_features,
    output:
        L.optimum(),
    params:
        optimisation=lambda w: run_cfg(w)["optimisation"],
        objective=objective,
        initial_temperature_C=lambda w: run_cfg(w)["waveform"]["initial_temperature_C"],
        seed=lambda w: run_cfg(w)["seed"],
    log:
        L.log("optimise"),
    threads: lambda w: run_cfg(w)["optimisation"]["parallel_starts"]
    script:
        "../scripts/optimise.py"
