# The chained model of each iteration, scored on the iteration's test simulations. A batch run's model is fitted
# on the training simulations (with model.pool_iterations those of every iteration so far); an adaptive run's
# (model.estimator: rls) is iteration k - 1's, rebased and updated with the training simulations streamed in
# plan order, which the Gamma gate may stop early: a checkpoint, since only then are they known (gate.json).


rule fit:
    input:
        train=training_files,
        test=test_features,
    output:
        model=L.model(),
        metrics=L.metrics(),
    wildcard_constraints:
        run=one_of(BATCH),
    params:
        model=lambda w: run_cfg(w)["model"],
    log:
        L.log("fit"),
    threads: lambda w: run_cfg(w)["model"]["order_search_jobs"]
    script:
        "../scripts/fit.py"


checkpoint fit_adaptive:
    input:
        unpack(lambda w: {"previous": layout(w.run).model(int(w.iter) - 1)} if int(w.iter) else {}),
        samples=L.samples(),
        box=L.box(),
        settings=L.plant_settings,
        test=test_features,
    output:
        model=L.model(),
        metrics=L.metrics(),
        gate=L.gate(),
    wildcard_constraints:
        run=one_of(ADAPTIVE),
    params:
        run=run_cfg,
    log:
        L.log("fit"),
    threads: 1
    script:
        "../scripts/fit_adaptive.py"
