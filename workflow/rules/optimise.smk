# Optimise the cycle on each iteration's model inside its box.


rule optimise:
    input:
        model="results/{run}/iter{iter}/model.h5",
        box="results/{run}/iter{iter}/box.json",
        train=lambda w: sim_files(w, "train", "results/{run}/iter{iter}/features/{sim}.h5"),
        test=lambda w: sim_files(w, "test", "results/{run}/iter{iter}/features/{sim}.h5"),
    output:
        "results/{run}/iter{iter}/optimum.json",
    params:
        optimisation=lambda w: run_cfg(w)["optimisation"],
        objective=objective,
        initial_temperature_C=lambda w: run_cfg(w)["waveform"]["initial_temperature_C"],
        seed=lambda w: run_cfg(w)["seed"],
    log:
        "logs/{run}/iter{iter}/optimise.log",
    threads: lambda w: run_cfg(w)["optimisation"]["parallel_starts"]
    script:
        "../scripts/optimise.py"
