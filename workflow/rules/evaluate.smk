# The evaluation protocol per method and seed.


rule evaluate:
    """10 (default: 2) deterministic manipulations of every seen and unseen bottle, and the robustness rerun."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
        **stage_files(CFG.evaluation.stage),
    output:
        csv=replaced(f"{RESULTS}/eval/{{method}}/{{seed}}.csv"),
        run=replaced(f"{RESULTS}/eval/{{method}}/{{seed}}.json"),
    params:
        failed=failure_mark("evaluate"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "evaluation"),
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/evaluate_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/evaluate_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: CFG.evaluation.workers
    resources:
        mem_mb=3000 * CFG.evaluation.workers,
        runtime=120,
    shell:
        with_summary(
            "{params.python} -m vtao_lib.eval.protocol --config {params.config} --variant {wildcards.method:q}"
            " --seed {wildcards.seed} --policy {input.policy:q} {params.encoder} --workers {threads}"
            " --out {output.csv:q} > {log:q} 2>&1"
        )
