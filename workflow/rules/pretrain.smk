# Masked VTAO pre-training, one job per encoder, and one report rule per encoder (02_pretrain).


rule pretrain:
    """Masked VTAO pre-training of one variant; resumes from its last epoch's checkpoint."""
    input:
        dataset=DATASET,
    output:
        encoder=replaced(f"{ART}/pretrain/{{variant}}/encoder.pt"),
        metadata=replaced(f"{ART}/pretrain/{{variant}}/metadata.json"),
    params:
        failed=failure_mark("pretrain"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "device", "pretrain", "dataset.processing.image_size"),
        out=lambda wc: f"{ART}/pretrain/{wc.variant}",
    wildcard_constraints:
        variant="|".join(PRETRAINED),
    log:
        f"logs/pretrain_{PROFILE}_{{variant}}.log",
    benchmark:
        f"{RESULTS}/runs/pretrain_{PROFILE}_{{variant}}.tsv"
    threads: 1
    resources:
        mem_mb=6000,
        runtime=240,
    shell:
        with_summary(
            verified(
                "{params.python} -m vtao_lib.pretrain --config {params.config} --variant {wildcards.variant}"
                " --dataset {input.dataset} --out {params.out} >> {log} 2>&1"
            )
        )


for _variant in PRETRAINED:

    rule:
        name:
            f"pretrain_report_{_variant}"
        input:
            nb=BASE / "notebooks/02_pretrain.ipynb",
            dataset=DATASET,
            metadata=f"{ART}/pretrain/{_variant}/metadata.json",
        output:
            nb=replaced(f"{RESULTS}/notebooks/02_pretrain_{_variant}_{PROFILE}.ipynb"),
            figures=replaced(pretrain_figures(_variant)),
        params:
            failed=failure_mark(f"pretrain_report_{_variant}"),
            papermill=PAPERMILL,
            python=PYTHON,
            config=RESOLVED,
            settings=fingerprint("seed", "pretrain", "dataset.processing"),
            variant=_variant,
            run_dir=lambda wc, input: str(Path(input.metadata).parent),
            figures_dir=lambda wc, output: str(Path(output.figures[0]).parent),
        log:
            f"logs/pretrain_report_{PROFILE}_{_variant}.log",
        benchmark:
            f"{RESULTS}/runs/pretrain_report_{PROFILE}_{_variant}.tsv"
        threads: 1
        resources:
            mem_mb=4000,
            runtime=20,
        shell:
            with_summary(
                verified(
                    "{params.papermill} {input.nb} {output.nb} -p variant {params.variant}"
                    " -p config_path {params.config} -p dataset_path {input.dataset} -p run_dir {params.run_dir}"
                    " -p figures_dir {params.figures_dir} >> {log} 2>&1"
                )
            )
