//! Rolls out one episode of any registered task and prints it as JSON: the reset state,
//! per-step actions, observations and rewards, and the final outcome.
//!
//! ```text
//! cargo run -p bbrl-envs --example rollout -- --task box_pushing_dense_bb --seed 3 \
//!     --params "[0.1, 0.0, ...35 numbers...]"
//! cargo run -p bbrl-envs --example rollout -- --task reacher5d_sparse --actions "[[0.1,0,0,0,0]]"
//! cargo run -p bbrl-envs --example rollout -- --request request.json   # or `-` for stdin
//! cargo run -p bbrl-envs --example rollout -- --list
//! ```
//! Without `--params`, a black-box rollout uses zero parameters (the robot holds its start
//! posture); without `--actions`, a step-based one takes a full episode of zero actions.

use std::io::Read;
use std::process::ExitCode;

use envs::{RolloutRequest, rollout_json};

fn parse<T: serde::de::DeserializeOwned>(flag: &str, text: &str) -> Result<T, String> {
    serde_json::from_str(text).map_err(|e| format!("{flag}: {e}"))
}

fn request(args: &[String]) -> Result<Option<RolloutRequest>, String> {
    let mut req = RolloutRequest::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        if flag == "--list" {
            for name in envs::task_names() {
                println!("{name}");
            }
            return Ok(None);
        }
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--request" => {
                let text = if value == "-" {
                    let mut s = String::new();
                    std::io::stdin()
                        .read_to_string(&mut s)
                        .map_err(|e| e.to_string())?;
                    s
                } else {
                    std::fs::read_to_string(value).map_err(|e| format!("{value}: {e}"))?
                };
                req = parse("--request", &text)?;
            }
            "--task" => req.task = value.clone(),
            "--seed" => req.seed = value.parse().map_err(|e| format!("--seed: {e}"))?,
            "--context" => req.context = Some(parse(flag, value)?),
            "--params" => req.params = Some(parse(flag, value)?),
            "--actions" => req.actions = Some(parse(flag, value)?),
            other => return Err(format!("unknown option `{other}`")),
        }
    }
    if req.task.is_empty() {
        return Err("--task (or --request) is required; --list shows the names".into());
    }
    Ok(Some(req))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = request(&args).and_then(|req| match req {
        None => Ok(()),
        Some(req) => {
            let doc = rollout_json(&req).map_err(|e| e.to_string())?;
            println!(
                "{}",
                serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
            );
            Ok(())
        }
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
