//! Provenance: what produced a run's numbers.

use std::path::Path;
use std::process::Command;

use serde::{Deserialize, Serialize};

/// Everything needed to trace a result back to the code, models and machine behind it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The commit the running `bbrl` binary was built from (`None` outside a checkout).
    #[serde(default)]
    pub build_commit: Option<String>,
    /// Whether the compiled sources (crates, manifests, lock file) differed from
    /// `build_commit` when the binary was built.
    #[serde(default)]
    pub build_dirty: Option<bool>,
    /// `git rev-parse HEAD` of the workspace when the run started, if it is a git
    /// checkout (it can differ from `build_commit` for a binary built earlier).
    pub git_commit: Option<String>,
    /// Whether the work tree had uncommitted changes when the run started.
    pub git_dirty: Option<bool>,
    /// Versions of the project's crates (name, version).
    pub crate_versions: Vec<(String, String)>,
    /// Version string of the loaded MuJoCo library.
    pub mujoco_version: String,
    /// SHA-256 of every model file the task loads (path, digest).
    pub model_files: Vec<(String, String)>,
    /// Seed of the run.
    pub seed: u64,
    /// Worker threads of the run.
    pub threads: usize,
    /// CPU model name.
    pub cpu_model: String,
    /// Logical cores of the machine.
    pub cores: usize,
    /// Operating system and architecture.
    pub os: String,
    /// Start time of the run's first invocation (seconds since the Unix epoch).
    pub started_unix: u64,
}

impl Provenance {
    /// Collects the provenance of a run of `task` started now from `workspace`.
    pub fn collect(workspace: &Path, task: &str, seed: u64, threads: usize) -> Self {
        let git = |args: &[&str]| {
            Command::new("git")
                .args(args)
                .current_dir(workspace)
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        };
        let git_commit = git(&["rev-parse", "HEAD"]);
        let git_dirty =
            git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty());
        let version = env!("CARGO_PKG_VERSION").to_string();
        let crate_versions = ["trpl-core", "movprim", "envs", "algos", "bench"]
            .iter()
            .map(|c| (c.to_string(), version.clone()))
            .collect();
        let model_files = envs::model_files_sha256(task)
            .map(|files| {
                files
                    .into_iter()
                    .map(|(p, d)| (p.display().to_string(), d))
                    .collect()
            })
            .unwrap_or_default();
        let started_unix = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let build_commit = Some(env!("BBRL_BUILD_COMMIT"))
            .filter(|c| !c.is_empty())
            .map(str::to_string);
        let build_dirty = match env!("BBRL_BUILD_DIRTY") {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        };
        Provenance {
            build_commit,
            build_dirty,
            git_commit,
            git_dirty,
            crate_versions,
            mujoco_version: mujoco_rs::mujoco_version().to_string(),
            model_files,
            seed,
            threads,
            cpu_model: cpu_model(),
            cores: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
            started_unix,
        }
    }
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_build_commit_is_recorded_in_a_checkout() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let p = Provenance::collect(&root, "no_such_task", 3, 1);
        if root.join(".git").exists() {
            let c = p.build_commit.expect("a build commit in a git checkout");
            assert!(
                c.len() == 40 && c.chars().all(|ch| ch.is_ascii_hexdigit()),
                "not a commit id: {c}"
            );
            assert!(p.build_dirty.is_some());
            // The checkout's commit is read separately, at run time.
            assert!(p.git_commit.is_some());
        } else {
            assert_eq!(p.build_commit, None);
        }
        assert_eq!(p.seed, 3);
        assert!(
            p.model_files.is_empty(),
            "an unknown task has no model files"
        );
    }
}
