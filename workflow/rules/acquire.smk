# After each iteration's optimum: optimisation.acquisitions more periodic runs, in batches of
# optimisation.acquisition_batch, each where the expected improvement over the best verified F so far is
# highest, on a Gaussian process of the verified cycles and (within a batch) the earlier proposals at
# their believed F (docs/design.md, section 8). Its schedule here, its simulation in
# simulate.smk (simulate_check), its result in the iteration's verify.json (verify.smk).


rule acquire:
    input:
        model=L.model(),
        box=L.box(),
        verified=verified_before,
        pending=pending_before,
        sampled=sampled_before,
    output:
        proposal=L.acquisition(),
        schedule=L.schedule(),
    wildcard_constraints:
        sim="acq[0-9]+",
    params:
        objective=objective,
        prior=lambda w: run_cfg(w)["optimisation"]["acquisition_prior"],
        region=lambda w: run_cfg(w)["optimisation"]["acquisition_region"],
        acquisitions=lambda w: run_cfg(w)["optimisation"]["acquisitions"],
        prediction_cycles=lambda w: run_cfg(w)["optimisation"]["prediction_cycles"],
        waveform=lambda w: run_cfg(w)["waveform"],
        schedule_cycles=lambda w: run_cfg(w)["sampling"]["warmup_cycles"] + run_cfg(w)["optimisation"]["verify_cycles"],
        seed=lambda w: run_cfg(w)["seed"] + 7919 * int(w.iter) + 104729 * (int(w.sim[3:]) + 1),
    log:
        L.log("acquire_{sim}"),
    script:
        "../scripts/acquire.py"
