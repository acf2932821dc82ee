# The chained model of each iteration: fitted on the training simulations (with model.pool_iterations those of
# every iteration so far), scored on the iteration's own test ones.


rule fit:
    input:
        train=training_files("results/{run}/iter{iter}/features/{sim}.h5"),
        test=lambda w: sim_files(w, "test", "results/{run}/iter{iter}/features/{sim}.h5"),
    output:
        model="results/{run}/iter{iter}/model.h5",
        metrics="results/{run}/iter{iter}/metrics.json",
    params:
        model=lambda w: run_cfg(w)["model"],
    log:
        "logs/{run}/iter{iter}/fit.log",
    threads: lambda w: run_cfg(w)["model"]["order_search_jobs"]
    script:
        "../scripts/fit.py"
