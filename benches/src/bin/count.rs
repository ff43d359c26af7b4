//! Runs one error chain once, for instruction counts that do not depend on the load:
//! `valgrind --tool=callgrind target/release/count accel_white_noise [seconds]` (a hold
//! at 200 Hz). `count.sh` takes the difference of 100 s and 1 s, which cancels the setup.

use imubench_benches::{chains, hold, simulate_all};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args
        .get(1)
        .map(String::as_str)
        .unwrap_or("accel_white_noise");
    let seconds: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(100.0);
    let (_, sensors) = chains()
        .into_iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("unknown chain {name}"));
    let loaded = hold(seconds, &sensors);
    println!("{name}: {} samples", simulate_all(&loaded));
}
