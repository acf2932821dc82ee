# Verify each optimum (and, at iteration 0, the box centre) by simulating it periodically:
# its schedule here, its simulation in simulate.smk (simulate_check), the comparison here.


rule periodic_schedule:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        lambda w: f"results/{w.run}/iter{w.iter}/{'optimum' if w.which == 'optimum' else 'box'}.json",
    output:
        "results/{run}/iter{iter}/schedules/{which}.json",
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        warmup=lambda w: run_cfg(w)["sampling"]["warmup_cycles"],
        cycles=lambda w: run_cfg(w)["optimisation"]["verify_cycles"],
    log:
        "logs/{run}/iter{iter}/schedule_{which}.log",
    script:
        "../scripts/periodic_schedule.py"


rule verify:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        optimum="results/{run}/iter{iter}/optimum.json",
        features=lambda w: [
            f"results/{w.run}/iter{w.iter}/features/{sim}.h5"
            for sim in verification_sims(w.run, int(w.iter))
        ],
        # for the progress line: every simulation note and the earlier verifications so far
        notes=lambda w: [
            f"results/{w.run}/iter{k}/records/{sim}.json"
            for k in range(int(w.iter) + 1)
            for sim in sims(w.run) + verification_sims(w.run, k)
        ],
        earlier=lambda w: [f"results/{w.run}/iter{k}/verify.json" for k in range(int(w.iter))],
    output:
        "results/{run}/iter{iter}/verify.json",
    params:
        objective=objective,
        iterations=lambda w: len(iterations(w.run)),
        total_simulations=lambda w: sum(len(sims(w.run)) + len(verification_sims(w.run, k))
                                        for k in iterations(w.run)),
    log:
        "logs/{run}/iter{iter}/verify.log",
    script:
        "../scripts/verify.py"
