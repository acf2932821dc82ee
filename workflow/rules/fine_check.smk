# The fine check (fine_check.levels; none when empty): after the last iteration, the run's answer and the
# iteration-0 box centre simulated again, periodically, on each level of finer plant settings; the summary
# shows every displacement and, with two levels, their Richardson extrapolation.


rule fine_check_settings:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    output:
        L.fine_settings(),
    wildcard_constraints:
        level="[0-9]+",
    params:
        settings=lambda w: {**run_cfg(w)[run_cfg(w)["plant"]], **run_cfg(w)["fine_check"]["levels"][int(w.level) - 1]},
    log:
        L.log("fine_check_settings_{level}", None),
    script:
        "../scripts/fine_check_settings.py"


rule fine_check_schedules:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        verifications=per_iteration("verify"),
        first_box=lambda w: layout(w.run).box(0),
    output:
        final=L.fine_file("schedules", "final"),
        centre=L.fine_file("schedules", "centre"),
        choice=L.fine_choice,
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        warmup=lambda w: run_cfg(w)["sampling"]["warmup_cycles"],
        cycles=lambda w: run_cfg(w)["optimisation"]["verify_cycles"],
    log:
        L.log("fine_check_schedules", None),
    script:
        "../scripts/fine_check_schedules.py"


rule simulate_fine:
    input:
        schedule=lambda w: layout(w.run).fine_file("schedules", w.sim.split("_L")[0]),
        settings=lambda w: layout(w.run).fine_settings(w.sim.split("_L")[1]),
    output:
        record=L.fine_file("records"),
        note=L.fine_file("notes"),
        features=L.fine_file("features"),
    wildcard_constraints:
        sim="(final|centre)_L[0-9]+",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
        features=_features_cmd,
        limits=_limits_cmd,
    log:
        L.log("simulate_fine_{sim}", None),
    threads: 1
    resources:
        mem_mb=1000,
    shell:
        _simulate_cmd("{input.schedule:q}")


rule fine_check:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        verifications=per_iteration("verify"),
        first_box=lambda w: layout(w.run).box(0),
        final=fine_features("final"),
        centre=fine_features("centre"),
    output:
        L.fine_check,
    params:
        objective=objective,
        levels=lambda w: run_cfg(w)["fine_check"]["levels"],
        ratio=lambda w: run_cfg(w)["fine_check"]["refinement_ratio"],
    log:
        L.log("fine_check", None),
    script:
        "../scripts/fine_check.py"
