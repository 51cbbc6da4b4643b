//! JSON front door: reads a JSON array of projection cases from stdin and prints a JSON
//! array of results (projected Gaussians, gradients, divergence parts), one per case.
//!
//! ```text
//! cargo run --release -p trpl-core --example project_json < cases.json
//! ```
//!
//! The case and result formats are documented in `trpl_core::json`.

use std::io::Read;

fn main() {
    let mut input = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut input) {
        eprintln!("cannot read stdin: {e}");
        std::process::exit(2);
    }
    match trpl_core::json::run(&input) {
        Ok(out) => println!("{out}"),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
