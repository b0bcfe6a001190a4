"""The ``simbench`` command line. Heavy modules are imported inside commands so --help is instant."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import typer

from simbench.errors import UserError, make_folder

app = typer.Typer(
    help="simbench: closed-loop driving benchmark on highway-env and SUMO (PDMS scoring).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _fail(message: str) -> None:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=2)


def _mode_option() -> Any:
    return typer.Option(
        "closed-loop", help="closed-loop: the ego drives | open-loop: moved along the reference log, each plan scored."
    )


def _traffic_option() -> Any:
    return typer.Option(
        None,
        help="reactive: the simulator's traffic | replay: the reference planner's log of the scenario and seed. "
        "Default: reactive in closed loop, replay in open loop.",
    )


def _agent_setting(agent: str, mode: str, traffic: str | None) -> tuple[str, str]:
    """The (mode, traffic) that an agent is asked to run in, checked: a setting that exists, an agent that
    can be built, and one that plans where open loop needs plans (UserError otherwise)."""
    from simbench.agent import check_agent
    from simbench.modes import resolve_setting

    mode, traffic = resolve_setting(mode, traffic)
    check_agent(agent, mode)
    return mode, traffic


@app.command("list")
def list_command() -> None:
    """List the registered agents and the shipped scenarios."""
    from simbench.agent import registered_agents
    from simbench.scenario import builtin_scenarios, load_scenario

    typer.echo("agents:")
    for name, target in sorted(registered_agents().items()):
        typer.echo(f"  {name:20s} {target}")
    typer.echo("scenarios:")
    for name in builtin_scenarios():
        spec = load_scenario(name)
        typer.echo(f"  {name:20s} [{spec.backend}] {spec.description}")


@app.command()
def run(
    agent: str = typer.Option(..., "--agent", "-a", help="Registered agent name, or 'module:Class'."),
    scenario: list[str] = typer.Option(..., "--scenario", "-s", help="Scenario name or YAML path (repeatable)."),
    episodes: int = typer.Option(10, min=1, help="Episodes per scenario (seeds seed .. seed+episodes-1)."),
    seed: int = typer.Option(0, min=0, help="First seed."),
    workers: int = typer.Option(1, min=1, help="Worker processes (process executor) or Ray CPUs (local Ray)."),
    executor: str = typer.Option("process", help="serial | process (supervised worker processes) | ray."),
    address: str | None = typer.Option(None, help="Ray cluster address (with --executor ray); default: local Ray."),
    plan_timeout: float = typer.Option(
        10.0, min=0.0, help="Seconds one act() may take; a slower plan fails its episode ('timeout'). 0: no limit."
    ),
    mode: str = _mode_option(),
    traffic: str | None = _traffic_option(),
    resume: bool = typer.Option(
        False, "--resume", help="Skip episodes (agent, scenario, seed, mode, traffic) already in --out."
    ),
    out: Path = typer.Option(Path("results.jsonl"), help="JSONL file; one line is appended per finished episode."),
    save_traces: Path | None = typer.Option(None, help="Keep each episode's trace (.npz) under this folder."),
) -> None:
    """Run episodes (closed loop by default), append results to --out and print a summary table."""
    import dataclasses
    import signal
    import warnings

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from simbench.backends import check_spec
    from simbench.executors import EXECUTORS, iter_results
    from simbench.leaderboard import build_leaderboard, repair_results
    from simbench.runner import Job, job_key
    from simbench.scenario import load_scenario

    if executor not in EXECUTORS:
        _fail(f"unknown executor '{executor}'; choose {', '.join(EXECUTORS)}")
    if address and executor != "ray":
        _fail("--address is for --executor ray")
    console = Console(stderr=True, width=None if sys.stderr.isatty() else 160)
    try:
        mode, traffic = _agent_setting(agent, mode, traffic)
        specs = [load_scenario(s) for s in scenario]
        for spec in specs:
            check_spec(spec)
        if out.is_dir():
            raise UserError(f"--out {out} is a folder; give a .jsonl file")
        make_folder(out.parent, "--out")
        if save_traces:
            make_folder(save_traces, "--save-traces")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            existing = repair_results(out)  # cuts a truncated last line so appending is safe
        for warning in caught:
            console.print(f"[yellow]warning:[/] {warning.message}")
    except UserError as error:
        _fail(str(error))
    names = {s: spec.name for s, spec in zip(scenario, specs)}
    jobs = [Job(agent, s, seed + k, mode, traffic) for s in scenario for k in range(episodes)]
    records = []
    if resume:
        done = {job_key(r): r for r in existing}
        keys = [job_key(dataclasses.asdict(dataclasses.replace(j, scenario=names[j.scenario]))) for j in jobs]
        records = [done[key] for key in dict.fromkeys(keys) if key in done]
        jobs = [j for j, key in zip(jobs, keys) if key not in done]
        console.print(f"resume: skipping {len(records)} episodes already in {out}; {len(jobs)} to run")
    columns = TextColumn(f"{agent} on {', '.join(s.name for s in specs)}"), BarColumn(), MofNCompleteColumn()
    written = 0
    # Ctrl-C must reach the loop below as KeyboardInterrupt. Fresh-clone CI runs once ignored it (cause not
    # found; the checks above set up pygame / SDL, which install signal handlers of their own).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with (
            open(out, "a") as handle,
            Progress(*columns, TimeElapsedColumn(), console=console) as progress,
        ):
            task = progress.add_task("episodes", total=len(jobs))
            traces = str(save_traces) if save_traces else None
            for record in iter_results(jobs, workers, executor, traces, plan_timeout, address=address):
                handle.write(json.dumps(record) + "\n")
                handle.flush()
                os.fsync(handle.fileno())
                written += 1
                records.append(record)
                progress.advance(task)
    except KeyboardInterrupt:
        console.print(
            f"[red]interrupted[/]: {written} of {len(jobs)} episodes written to {out}; "
            "episodes in flight are lost. Rerun the same command with --resume to finish."
        )
        raise typer.Exit(code=130) from None
    except UserError as error:
        _fail(str(error))
    _print_table(build_leaderboard(records), console)
    failed = [r for r in records if r.get("failure")]
    for record in failed:
        console.print(f"[yellow]failed[/] {record['scenario']} seed {record['seed']}: {record['failure']}")
    console.print(f"results appended to {out}")
    if records and len(failed) == len(records):
        console.print("[red]every episode failed[/]: see the reasons above")
        raise typer.Exit(code=1)


def _print_table(rows: list[dict], console) -> None:
    from rich.table import Table

    from simbench.leaderboard import shown_columns

    table = Table(title="simbench summary (scores are 0-1 fractions)")
    columns = shown_columns(rows)
    for column in columns:
        table.add_column(column, justify="left" if column in ("agent", "scenario") else "right")
    for row in rows:
        table.add_row(
            *[f"{row[c]:.3f}" if isinstance(row[c], float) else "-" if row[c] is None else str(row[c]) for c in columns]
        )
    console.print(table)


def _print_paired(rows: list[dict], first: str, second: str, console) -> None:
    from rich.table import Table

    table = Table(title=f"paired by seed: PDMS of {first} - {second} (95% bootstrap interval)")
    for column in ("scenario", "seeds", "difference", "95% interval"):
        table.add_column(column, justify="left" if column == "scenario" else "right")
    for row in rows:
        interval = f"[{row['low']:+.3f}, {row['high']:+.3f}]"
        table.add_row(row["scenario"], str(row["seeds"]), f"{row['difference']:+.3f}", interval)
    console.print(table)


def _print_comparison(comparison, console) -> None:
    import math

    from rich.table import Table

    from simbench.compare import OPEN_LOOP_L2, OPEN_LOOP_PDMS, REACTIVE_PDMS, REPLAY_PDMS

    names = (REACTIVE_PDMS, REPLAY_PDMS, OPEN_LOOP_PDMS, OPEN_LOOP_L2)
    table = Table(title=f"PDMS in the three settings, mean over {comparison.scenes} shared scenes")
    for column in ("agent", *names, "plan collision"):
        table.add_column(column, justify="left" if column == "agent" else "right")
    for agent in comparison.agents:
        table.add_row(agent.agent, *(f"{agent.values[n]:.3f}" for n in names), f"{agent.plan_collision:.3f}")
    console.print(table)
    table = Table(title=f"Spearman rank correlation across {len(comparison.agents)} agents (95% bootstrap over scenes)")
    for column in ("first", "second", "rho", "95% interval"):
        table.add_column(column, justify="left" if column in ("first", "second") else "right")
    for c in comparison.correlations:
        interval = "-" if math.isnan(c.low) else f"[{c.low:+.2f}, {c.high:+.2f}]"
        table.add_row(c.first, c.second, f"{c.rho:+.2f}", interval)
    console.print(table)
    if comparison.left_out:
        console.print(f"left out (results missing in some setting): {', '.join(comparison.left_out)}")


@app.command()
def leaderboard(
    results: list[Path] = typer.Argument(..., help="One or more JSONL results files."),
    csv: Path | None = typer.Option(None, "--csv", help="Write the leaderboard as CSV here."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Write a figure here (e.g. leaderboard.png): PDMS with 95% bootstrap CIs, sub-metrics."
    ),
    markdown: Path | None = typer.Option(None, "--markdown", help="Write the leaderboard as a Markdown table."),
    summary: Path | None = typer.Option(
        None, "--summary", help="Write a compact Markdown table: per agent, mean PDMS [95% CI] and PDMS per scenario."
    ),
    paired: tuple[str, str] | None = typer.Option(
        None, "--paired", help="Two agents A B: print the per-seed difference A - B of PDMS with its 95% interval."
    ),
    compare_modes: bool = typer.Option(
        False,
        "--compare-modes",
        help="Per agent, PDMS closed loop reactive / replay and open loop side by side, and their rank correlations.",
    ),
) -> None:
    """Aggregate results into one row per agent x setting x scenario, plus a mean row per agent and setting.

    The CSV ends with 95% percentile-bootstrap intervals of PDMS and of the at-fault rate."""
    from rich.console import Console

    from simbench.compare import compare_modes as compare
    from simbench.leaderboard import (
        build_leaderboard,
        paired_difference,
        read_results,
        write_csv,
        write_markdown,
        write_summary,
    )

    console = Console(width=None if sys.stdout.isatty() else 160)
    try:
        records = read_results(results)
        differences = paired_difference(records, *paired) if paired else None
        comparison = compare(records) if compare_modes else None
    except UserError as error:
        _fail(str(error))
    rows = build_leaderboard(records)
    if not rows:
        _fail("no episode records in the given files")
    _print_table(rows, console)
    if differences:
        _print_paired(differences, *paired, console)
    if comparison:
        _print_comparison(comparison, console)
    if csv:
        write_csv(rows, csv)
        typer.echo(f"wrote {csv}")
    if markdown:
        write_markdown(rows, markdown)
        typer.echo(f"wrote {markdown}")
    if summary:
        write_summary(rows, summary)
        typer.echo(f"wrote {summary}")
    if plot:
        from simbench.plot import plot_leaderboard

        plot_leaderboard(records, plot)
        typer.echo(f"wrote {plot}")


@app.command()
def render(
    out: Path = typer.Option(..., "--out", "-o", help="Animation to write: .gif or .mp4."),
    trace: Path | None = typer.Option(None, "--trace", help="A saved trace (.npz from run --save-traces)."),
    agent: str | None = typer.Option(None, "--agent", "-a", help="Play this agent first (with --scenario)."),
    scenario: str | None = typer.Option(None, "--scenario", "-s", help="Scenario name or YAML path."),
    seed: int = typer.Option(0, min=0, help="Episode seed (with --agent)."),
    mode: str = _mode_option(),
    traffic: str | None = _traffic_option(),
    every: int = typer.Option(2, min=1, help="Keep every n-th 10 Hz step (2: 5 frames/s)."),
    size: int = typer.Option(512, min=128, help="Frame width and height in pixels."),
) -> None:
    """Animate an episode: top-down view around the ego with the plan, its modes and the episode's scores.

    Either --trace FILE (no simulation is run; the trace knows its setting) or --agent A --scenario S
    [--seed K] [--mode M] [--traffic T] (plays the episode in that setting, as run does, then draws its
    trace). In open loop the ego is the log's, drawn with the expert's plan beside the agent's."""
    from simbench.modes import CLOSED_LOOP
    from simbench.render import RenderConfig, check_output, load_trace, render_trace

    by_trace = trace is not None and agent is None and scenario is None
    config = RenderConfig(size=size, every=every)
    try:
        check_output(out)
        if not (by_trace or (trace is None and agent and scenario)):
            raise UserError("give either --trace FILE, or --agent and --scenario")
        if by_trace and (mode != CLOSED_LOOP or traffic is not None):
            raise UserError("--mode and --traffic go with --agent: a saved trace was played in its own setting")
        frames = (
            render_trace(load_trace(trace), out, config)
            if by_trace
            else _render_episode(agent, scenario, seed, _agent_setting(agent, mode, traffic), out, config)
        )
    except UserError as error:
        _fail(str(error))
    typer.echo(f"wrote {out} ({frames} frames)")


def _render_episode(agent: str, scenario: str, seed: int, setting: tuple[str, str], out: Path, config) -> int:
    import tempfile

    from simbench.render import load_trace, render_trace
    from simbench.runner import Job, run_episode, trace_path
    from simbench.scenario import load_scenario

    job = Job(agent, scenario, seed, *setting)
    spec = load_scenario(scenario)
    with tempfile.TemporaryDirectory(prefix="simbench-render-") as folder:
        record = run_episode(job, save_traces=folder)
        path = trace_path(folder, job.agent, spec.name, job.seed, job.mode, job.traffic)
        if not path.exists():
            raise UserError(f"the episode produced no trace: {record.get('failure')}")
        return render_trace(load_trace(path), out, config)


@app.command()
def collect(
    scenario: list[str] = typer.Option(..., "--scenario", "-s", help="Scenario name or YAML path (repeatable)."),
    episodes: int = typer.Option(20, min=1, help="Episodes per scenario (seeds seed .. seed+episodes-1)."),
    seed: int = typer.Option(0, min=0, help="First seed (keep evaluation seeds out of training data)."),
    out: Path = typer.Option(..., help="Dataset folder: one shard per episode plus manifest.json."),
    expert: str = typer.Option("pdm-closed", help="The agent whose plans are the labels."),
    noise: float = typer.Option(0.0, min=0.0, max=1.0, help="Share of episodes with control noise (recovery data)."),
    workers: int = typer.Option(1, min=1, help="Worker processes."),
    driver: str | None = typer.Option(
        None, help="Agent whose plans are executed while the expert's are recorded (DAgger); default: the expert."
    ),
) -> None:
    """Roll out an expert and store 2 Hz training frames; existing shards are kept (resumable)."""
    from rich.progress import Progress

    from simbench.agent import check_agent
    from simbench.collect import CollectionError
    from simbench.collect import collect as run_collect
    from simbench.scenario import load_scenario

    try:
        check_agent(expert)
        if driver:
            check_agent(driver)
        for name in scenario:
            load_scenario(name)
        make_folder(out, "--out")
    except UserError as error:
        _fail(str(error))
    try:
        with Progress() as progress:
            task = progress.add_task("collecting episodes", total=len(scenario) * episodes)
            manifest = run_collect(
                list(scenario),
                episodes,
                seed,
                out,
                expert,
                noise,
                workers,
                progress=lambda: progress.advance(task),
                driver=driver,
            )
            progress.update(task, completed=len(scenario) * episodes)
    except CollectionError as error:  # not the user's mistake (exit 1, not 2): the dataset is incomplete
        typer.secho(f"error: {error}", fg=typer.colors.RED, err=True)
        raise typer.Exit(code=1) from None
    typer.echo(f"{manifest['frames']} frames in {len(manifest['shards'])} shards under {out}")


@app.command()
def train(
    name: str = typer.Argument(..., help="What to train: a trainer registered under 'simbench.trainers'."),
    config: Path = typer.Option(..., "--config", "-c", help="Training recipe (YAML) from configs/."),
    out: Path | None = typer.Option(None, help="Output folder (default: the recipe's own)."),
) -> None:
    """Train a learned agent from a recipe in configs/ (e.g. `simbench train teacher -c configs/teacher.yaml`)."""
    from simbench.training import load_trainer

    if not config.exists():
        _fail(f"config file not found: {config}")
    try:
        trainer = load_trainer(name)
        trainer(config, out)
    except UserError as error:
        _fail(str(error))


def main() -> None:
    try:
        app()
    except UserError as error:
        typer.secho(f"error: {error}", fg=typer.colors.RED, err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
