# The paper's tables and figures (05_report).


rule report:
    """The paper's tables and figures beside its numbers, rendered to HTML."""
    input:
        nb=BASE / "notebooks/05_report.ipynb",
        evals=expand(f"{RESULTS}/eval/{{method}}/{{seed}}.csv", method=RL_METHODS, seed=SEEDS),
        curves=expand(f"{RL_DIR}/{{method}}/{{seed}}/stage{LAST_STAGE}/stage{LAST_STAGE}_final.zip", method=RL_METHODS, seed=SEEDS),
        pretrain=[f for v in PRETRAINED for f in pretrain_figures(v)],
    output:
        nb=replaced(f"{RESULTS}/notebooks/05_report_{PROFILE}.ipynb"),
        html=replaced(f"{RESULTS}/notebooks/05_report_{PROFILE}.html"),
        main=replaced(f"{RESULTS}/tables/main.md"),
        ablation=replaced(f"{RESULTS}/tables/ablation.md"),
    params:
        failed=failure_mark("report"),
        figures_dir=lambda wc, output: str(Path(output.nb).parents[1] / "figures"),  # the report's own PNGs
        eval_dir=lambda wc, input: str(Path(input.evals[0]).parents[1]),
        tables=lambda wc, output: str(Path(output.main).parent),
        notebooks=lambda wc, output: str(Path(output.nb).parent),
        papermill=PAPERMILL,
        python=PYTHON,
        config=RESOLVED,
        methods=json.dumps(list(dict.fromkeys(TABLE1_METHODS + TABLE2_METHODS))),
        aliases=json.dumps(RL_ALIASES),
        rl_dir=lambda wc, input: str(Path(input.curves[0]).parents[3]),
        html_name=f"05_report_{PROFILE}",
    log:
        f"logs/report_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/report_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        with_summary(
            "({params.papermill} {input.nb} {output.nb} -p config_path {params.config} -p eval_dir {params.eval_dir}"
            " -p rl_dir {params.rl_dir} -p figures_dir {params.figures_dir} -p tables_dir {params.tables}"
            " -y '{{methods: {params.methods}, aliases: {params.aliases}}}'"
            " && {params.python} -m jupyter nbconvert --to html {output.nb} --output-dir {params.notebooks}"
            " --output {params.html_name}) > {log} 2>&1"
        )


rule record_diff:
    """The run's evaluation against the committed record's, method by method (printed when the run ends)."""
    input:
        evals=expand(f"{RESULTS}/eval/{{method}}/{{seed}}.csv", method=RL_METHODS, seed=SEEDS),
    output:
        replaced(f"{RESULTS}/tables/record_diff.md"),
    params:
        python=PYTHON,
        run=f"{RESULTS}/eval",
        record=str(RECORD / "eval"),
    log:
        f"logs/record_diff_{PROFILE}.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    shell:
        "{params.python} -m vtao_lib.eval.record_diff {params.run:q} {params.record:q} --out {output:q} > {log} 2>&1"
