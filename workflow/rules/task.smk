# The task: bottle set, scene and rewards along a scripted motion (00_task).


rule task:
    """The bottle set, the ego-centric scene with tactile readouts, rewards along a scripted motion."""
    input:
        nb=BASE / "notebooks/00_task.ipynb",
    output:
        nb=replaced(f"{RESULTS}/notebooks/00_task_{PROFILE}.ipynb"),
        bottles=replaced(f"{RESULTS}/figures/bottles.png"),
        scene=replaced(f"{RESULTS}/figures/scene.png"),
        ego=replaced(f"{RESULTS}/figures/ego_views.png"),
        rewards=replaced(f"{RESULTS}/figures/task_rewards.png"),
    params:
        failed=failure_mark("task"),
        figures_dir=lambda wc, output: str(Path(output.bottles).parent),
        papermill=PAPERMILL,
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("env", "bottles", "task_figures"),
        image_size=CFG.env.image_size,
    log:
        f"logs/task_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/task_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    shell:
        with_summary(
            "{params.papermill} {input.nb} {output.nb} -p config_path {params.config} -p image_size {params.image_size}"
            " -p figures_dir {params.figures_dir} > {log} 2>&1"
        )
