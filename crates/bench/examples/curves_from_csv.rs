//! Redraws a report's learning curves from its combined `metrics.csv` alone:
//!
//! ```sh
//! cargo run -p bbrl-bench --example curves_from_csv -- docs/results/<name>/metrics.csv \
//!     docs/results/<name> "Meta-World ML1"
//! ```
//!
//! writes `curves.png` and `curves.svg` into the output folder, binned and drawn exactly
//! as `bbrl report` draws them (success panels only for tables whose task has a success
//! criterion, read from the file's `table` column).

use std::path::PathBuf;

use anyhow::{Context, bail};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [csv, out, rest @ ..] = args.as_slice() else {
        bail!("usage: curves_from_csv <metrics.csv> <output folder> [title]");
    };
    let title = rest.first().map_or("learning curves", String::as_str);
    let csv = PathBuf::from(csv);
    let text = std::fs::read_to_string(&csv).with_context(|| csv.display().to_string())?;
    let runs = bench::report::parse_combined_csv(&csv, &text)?;
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).with_context(|| out.display().to_string())?;
    // The table column of the first row says whether the task has a success criterion.
    let table: u8 = text
        .lines()
        .nth(1)
        .and_then(|row| row.split(',').next())
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or(0);
    bench::report::write_curves(&out, title, &runs, bench::table_has_success(table))?;
    println!("{} runs → {}", runs.len(), out.join("curves.png").display());
    Ok(())
}
