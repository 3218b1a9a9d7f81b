"""The benchmark's picture: per scene, success rate over time and the planning times of the
solved runs, per configuration."""

from __future__ import annotations

from pathlib import Path


def plot(records: list[dict], scenes: list[str], configs: list[str], time_limit: float,
         path: Path) -> Path:
    """Per scene: success rate against time (the fraction of runs solved by then; log time, since
    solutions often come far below the limit), and the distribution of the solved runs'
    planning times, per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    solved_times = [r["time"] for r in records if r["solved"] and r["time"]]
    earliest = min([time_limit / 1000, *solved_times]) / 2
    fig, axes = plt.subplots(len(scenes), 2, figsize=(11, 3.6 * len(scenes)), squeeze=False)
    for (success_ax, time_ax), scene in zip(axes, scenes):
        box_data, labels = [], []
        for config in configs:
            mine = [r for r in records if r["scene"] == scene and r["config"] == config]
            times = sorted(r["time"] for r in mine if r["solved"])
            if mine:
                steps = [earliest, *times, time_limit]
                rates = [0.0, *((i + 1) / len(mine) for i in range(len(times))), len(times) / len(mine)]
                success_ax.step(steps, rates, where="post", label=config)
            box_data.append(times)
            labels.append(f"{config}\n{len(times)}/{len(mine)} solved")
        success_ax.set(title=f"{scene}: success rate over time", xlabel="planning time (s)",
                       ylabel="fraction of runs solved", xscale="log", xlim=(earliest, time_limit),
                       ylim=(-0.02, 1.02))
        success_ax.legend(loc="lower right")
        time_ax.boxplot(box_data, showmeans=True)
        time_ax.set_xticks(range(1, len(labels) + 1), labels)
        time_ax.set(title=f"{scene}: planning time of solved runs", ylabel="time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

