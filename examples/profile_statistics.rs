//! Runs the analysis of a preset simulated in memory many times, for a profiler:
//! `cargo build --release --example profile_statistics &&
//! perf record target/release/examples/profile_statistics thesis-iphone4-gyro 200`.
//! Prints the time per segment (the `statistics` criterion bench is the figure to quote).

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("thesis-iphone4-gyro", String::as_str);
    let reps: usize = args.get(2).map_or(100, |s| s.parse().expect("a count"));
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let loaded = imubench::scenario::load(std::path::Path::new(&path), &[]).expect("a preset");
    let ds = imubench::pipeline::simulate_in_memory(&loaded);
    let segments: usize = ds.sensors.iter().map(|s| s.segments.len()).sum();
    // The first analysis runs with an empty memo of quantized moments (as `imubench
    // analyze` does); the repeats find the moments remembered.
    let t_cold = std::time::Instant::now();
    std::hint::black_box(imubench::analysis::analyze(std::hint::black_box(&ds), 0.99).unwrap());
    let cold = t_cold.elapsed().as_secs_f64();
    println!(
        "{name}: first analysis (memo empty) {:.1} us/segment",
        cold / segments as f64 * 1e6
    );
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(imubench::analysis::analyze(std::hint::black_box(&ds), 0.99).unwrap());
    }
    let per = t0.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{name}: {segments} segments, {:.1} us/segment (mean of {reps} repeats)",
        per / segments as f64 * 1e6
    );
}
