# The dataset: capture (per shard) -> process (per shard) -> dataset -> dataset_report (01_dataset).


rule capture:
    """One shard of the synthetic human capture (raw streams per trajectory); resumes per trajectory."""
    output:
        manifest=replaced(f"{ART}/raw/shard_{{shard}}.json"),
    params:
        failed=failure_mark("capture"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset.capture"),
        raw_root=lambda wc, output: str(Path(output.manifest).parent),
    log:
        f"logs/capture_{PROFILE}_{{shard}}.log",
    benchmark:
        f"{RESULTS}/runs/capture_{PROFILE}_{{shard}}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=120,
    shell:
        with_summary(
            "{params.python} -m vtao_lib.data.pipeline capture --config {params.config} --shard {wildcards.shard}"
            " --raw-root {params.raw_root} --manifest {output.manifest} > {log} 2>&1"
        )


rule process:
    """The paper's processing of one shard: sync, calibration, crop/resize, binarise, retarget."""
    input:
        manifest=f"{ART}/raw/shard_{{shard}}.json",
    output:
        shard=replaced(f"{ART}/dataset/shards/shard_{{shard}}.h5"),
    params:
        failed=failure_mark("process"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("dataset.processing"),
    log:
        f"logs/process_{PROFILE}_{{shard}}.log",
    benchmark:
        f"{RESULTS}/runs/process_{PROFILE}_{{shard}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    shell:
        with_summary(
            "{params.python} -m vtao_lib.data.pipeline process --config {params.config}"
            " --manifest {input.manifest} --out {output.shard} > {log} 2>&1"
        )


rule dataset:
    """All shards into one HDF5 file with a trajectory-level train/validation split."""
    input:
        shards=expand(f"{ART}/dataset/shards/shard_{{shard}}.h5", shard=SHARDS),
    output:
        replaced(DATASET),
    params:
        failed=failure_mark("dataset"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset.processing.validation_fraction"),
    log:
        f"logs/dataset_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/dataset_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        with_summary(
            verified(
                "{params.python} -m vtao_lib.data.pipeline merge --config {params.config} --out {output}"
                " {input.shards} >> {log} 2>&1",
                files="{input.shards}",
                rule="process",
                shards=True,
            )
        )


rule dataset_report:
    """Frames with tactile overlays, retargeted robot hands, activation rates, O, lengths, replays."""
    input:
        nb=BASE / "notebooks/01_dataset.ipynb",
        dataset=DATASET,
        manifests=expand(f"{ART}/raw/shard_{{shard}}.json", shard=SHARDS),
    output:
        nb=replaced(f"{RESULTS}/notebooks/01_dataset_{PROFILE}.ipynb"),
        figures=replaced(DATASET_FIGURES),
    params:
        failed=failure_mark("dataset_report"),
        figures_dir=lambda wc, output: str(Path(output.figures[0]).parent),
        papermill=PAPERMILL,
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset", "env", "bottles"),
        raw_root=lambda wc, input: str(Path(input.manifests[0]).parent),
    log:
        f"logs/dataset_report_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/dataset_report_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        with_summary(
            verified(
                "{params.papermill} {input.nb} {output.nb} -p config_path {params.config}"
                " -p dataset_path {input.dataset} -p raw_root {params.raw_root}"
                " -p figures_dir {params.figures_dir} >> {log} 2>&1"
            )
        )
