# One simulation per sample, through the package CLI and the shared cache.


rule simulate:
    input:
        schedule="results/{run}/iter{iter}/schedules/{sim}.json",
        settings="results/{run}/plant_settings.yaml",
    output:
        record="results/{run}/iter{iter}/records/{sim}.h5",
        note="results/{run}/iter{iter}/records/{sim}.json",
    params:
        python=PYTHON,
        plant=lambda w: run_cfg(w)["plant"],
        cache=lambda w: run_cfg(w)["cache_dir"],
    log:
        "logs/{run}/iter{iter}/simulate_{sim}.log",
    threads: 1
    resources:
        mem_mb=500,
    shell:
        "{params.python:q} -m fea simulate --plant {params.plant} --settings {input.settings:q}"
        " --schedule {input.schedule:q} --out {output.record:q} --cache {params.cache:q}"
        " --provenance {output.note:q} 2> {log:q}"
