# Curriculum RL per method and seed: stage 1 -> stage 2 -> rl_report (03_rl).


rule rl_stage1:
    """Curriculum stage 1 (bottle fixed, stage-1 rewards) of one method and seed; resumes from checkpoints."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
    output:
        **replaced(stage_files(1)),
    params:
        failed=failure_mark("rl_stage1"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        out=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_stage1_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_stage1_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: CFG.rl.n_envs
    resources:
        mem_mb=4000,
        runtime=240,
    shell:
        with_summary(
            "{params.python} -m vtao_lib.rl.curriculum --config {params.config} --variant {wildcards.method:q}"
            " --seed {wildcards.seed} --stage 1 --out {params.out:q} {params.encoder} > {log:q} 2>&1"
        )


rule rl_stage2:
    """Curriculum stage 2 (bottle free, stage-2 rewards) from the stage-1 weights."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
        **stage_files(1, prefix="init_"),
    output:
        **replaced(stage_files(2)),
    params:
        failed=failure_mark("rl_stage2"),
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        out=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_stage2_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_stage2_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: CFG.rl.n_envs
    resources:
        mem_mb=4000,
        runtime=480,
    shell:
        with_summary(
            "{params.python} -m vtao_lib.rl.curriculum --config {params.config} --variant {wildcards.method:q}"
            " --seed {wildcards.seed} --stage 2 --out {params.out:q} --init {input.init_policy:q} {params.encoder}"
            " > {log:q} 2>&1"
        )


rule rl_report:
    """Training success, reward terms, honesty and an ego-view rollout strip of one trained method."""
    input:
        nb=BASE / "notebooks/03_rl.ipynb",
        encoder=lambda wc: encoder_of(wc.method),
        **stage_files(LAST_STAGE),
    output:
        nb=replaced(f"{RESULTS}/notebooks/03_rl_{{method}}_{{seed}}_{PROFILE}.ipynb"),
        curves=replaced(f"{RESULTS}/figures/rl_{{method}}_{{seed}}_curves.png"),
    params:
        failed=failure_mark("rl_report"),
        figures_dir=lambda wc, output: str(Path(output.curves).parent),
        papermill=PAPERMILL,
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        run_dir=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=lambda wc, input: input.encoder[0] if input.encoder else "",
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_report_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_report_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        with_summary(
            "{params.papermill} {input.nb} {output.nb:q} -p variant {wildcards.method:q} -p seed {wildcards.seed}"
            " -p config_path {params.config} -p run_dir {params.run_dir:q} -p encoder_path '{params.encoder}'"
            " -p figures_dir {params.figures_dir} > {log:q} 2>&1"
        )
