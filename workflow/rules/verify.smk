# Verify each optimum (and, at iteration 0, the box centre) by simulating it periodically:
# its schedule here, its simulation in simulate.smk (simulate_check), the comparison here.
# verify.json also holds the acquisitions of the iteration (acquire.smk).


rule periodic_schedule:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        lambda w: (layout(w.run).optimum if w.which == "optimum" else layout(w.run).box)(w.iter),
    output:
        L.schedule(sim="{which}"),
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        warmup=lambda w: run_cfg(w)["sampling"]["warmup_cycles"],
        cycles=lambda w: run_cfg(w)["optimisation"]["verify_cycles"],
    log:
        L.log("schedule_{which}"),
    script:
        "../scripts/periodic_schedule.py"


rule verify:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        optimum=L.optimum(),
        features=lambda w: [layout(w.run).features(w.iter, sim) for sim in verification_sims(w.iter)],
        acquisitions=lambda w: [layout(w.run).acquisition(w.iter, sim) for sim in acquisition_sims(run_cfg(w))],
        acquired=lambda w: [layout(w.run).features(w.iter, sim) for sim in acquisition_sims(run_cfg(w))],
        # for the progress line: every simulation note and the earlier verifications so far
        notes=lambda w: [layout(w.run).note(k, sim) for k in range(int(w.iter) + 1)
                         for sim in simulated(w.run, k, verification=True)],
        earlier=lambda w: [layout(w.run).verify(k) for k in range(int(w.iter))],
    output:
        L.verify(),
    params:
        objective=objective,
        iterations=lambda w: len(iterations(w.run)),
        total_simulations=lambda w: sum(len(sampled_sims(run_cfg(w)["sampling"])) + len(checked_sims(run_cfg(w), k))
                                        for k in iterations(w.run)),
    log:
        L.log("verify"),
    script:
        "../scripts/verify.py"
