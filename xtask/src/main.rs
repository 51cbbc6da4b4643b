//! Project automation, run as `cargo xtask <command>`.
//!
//! - `setup`: fetch, verify and place MuJoCo 3.17.0 and the task models.
//! - `test`: setup if needed, then exactly what CI checks (fmt, clippy, rustdoc, tests).
//! - `reproduce <table> [options]`: setup if needed, then run a paper experiment with
//!   the `bbrl` runner in release mode.

mod root;
mod setup;

use std::path::Path;
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  setup [--force]            fetch, verify and place MuJoCo 3.17.0 and the task models
  test                       setup if needed, then fmt --check, clippy -D warnings,
                             cargo doc (RUSTDOCFLAGS=-D warnings), tests
  reproduce <table> [opts]   run a paper experiment (e.g. `reproduce table2 --budget smoke`);
                             options are passed to `bbrl reproduce` (see `--help` there)
  reproduce <table> --slurm [opts]
                             the same runs as one SLURM job array: `bbrl sweep` with the
                             other options (`--partition`, `--time`, `--wait`, ...)

environment:
  BBRL_MUJOCO_DIR   use an existing MuJoCo 3.17.0 `lib/` folder instead of fetching one
  BBRL_ASSETS_DIR   use an existing folder of task models (one sub-folder per task)
";

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("setup") => {
            let force = match args.get(1).map(String::as_str) {
                None => false,
                Some("--force") => true,
                Some(other) => bail!("unknown option `{other}` for setup\n\n{USAGE}"),
            };
            setup::run(&root::project_root()?, force)
        }
        Some("test") => {
            if args.len() > 1 {
                bail!("`test` takes no options\n\n{USAGE}");
            }
            test(&root::project_root()?)
        }
        Some("reproduce") => reproduce(&root::project_root()?, &args[1..]),
        Some("-h" | "--help" | "help") | None => {
            print!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown command `{other}`\n\n{USAGE}"),
    }
}

/// Runs `cargo <args>` in the workspace root and fails if it fails.
fn cargo(root: &Path, args: &[&str]) -> Result<()> {
    cargo_with_env(root, &[], args)
}

/// [`cargo`] with extra environment variables `(name, value)` for the child.
fn cargo_with_env(root: &Path, env: &[(&str, &str)], args: &[&str]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let prefix: String = env.iter().map(|(k, v)| format!("{k}={v} ")).collect();
    eprintln!("$ {prefix}cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(root)
        .status()
        .with_context(|| format!("could not start `{cargo}`"))?;
    if !status.success() {
        bail!("`cargo {}` failed ({status})", args.join(" "));
    }
    Ok(())
}

/// What CI runs: setup, formatting, lints, rustdoc without warnings, every test of the
/// workspace.
fn test(root: &Path) -> Result<()> {
    let start = std::time::Instant::now();
    setup::run(root, false)?;
    cargo(root, &["fmt", "--all", "--check"])?;
    cargo(
        root,
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    // Every rustdoc warning (broken links, bad code blocks, ...) fails the check.
    cargo_with_env(
        root,
        &[("RUSTDOCFLAGS", "-D warnings")],
        &["doc", "--workspace", "--no-deps"],
    )?;
    cargo(root, &["test", "--workspace"])?;
    eprintln!(
        "xtask test: all checks passed in {:.0} s",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Builds the runner in release mode and hands the experiment to it: `bbrl reproduce`,
/// or `bbrl sweep` (a SLURM job array) when `--slurm` is among the options.
///
/// The runner is started through `cargo run`, which knows where the binary is; a path
/// such as `<root>/target/release/bbrl` would be wrong (or stale) when the target dir is
/// elsewhere (`CARGO_TARGET_DIR`, `build.target-dir`).
fn reproduce(root: &Path, args: &[String]) -> Result<()> {
    let slurm = args.iter().any(|a| a == "--slurm");
    let args: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| *a != "--slurm")
        .collect();
    let command = if slurm { "sweep" } else { "reproduce" };
    if args.is_empty() {
        bail!("`reproduce` needs a table, e.g. `cargo xtask reproduce table2`\n\n{USAGE}");
    }
    setup::run(root, false)?;
    let mut cargo_args = vec![
        "run",
        "--release",
        "--package",
        "bbrl-bench",
        "--bin",
        "bbrl",
        "--",
        command,
    ];
    cargo_args.extend(args);
    cargo(root, &cargo_args)
}
