//! The process harness of the limit tests: the built binary run under an address-space
//! limit (`ulimit -v`) and a wall-clock limit, and the assertions every refusal shares.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space limit of the child: far above what any case needs (tens of MB), far
/// below what the runaway cases asked for (64 GB).
pub(crate) const MEMORY_LIMIT_KB: u64 = 2 * 1024 * 1024;
/// Wall-clock limit of one case (the machine is shared: generous, but finite).
pub(crate) const TIME_LIMIT: Duration = Duration::from_secs(120);

/// What a limited run did.
pub(crate) struct Outcome {
    /// Exit code; `None` if killed (time limit) or ended by a signal.
    pub(crate) code: Option<i32>,
    pub(crate) stdout: String,
    pub(crate) stderr: String,
    pub(crate) timed_out: bool,
}

/// How the child's stdout is connected.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Stdout {
    /// Captured.
    Piped,
    /// A pipe whose reading end is closed before the child writes (`| head -0`).
    Closed,
}

/// Runs the binary under `ulimit -v` and [`TIME_LIMIT`] (killed when it runs over).
pub(crate) fn run_limited(args: &[&str], cwd: &Path, stdout: Stdout) -> Outcome {
    let mut command = Command::new("sh");
    command
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_imubench"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    match stdout {
        Stdout::Piped => command.stdout(Stdio::piped()),
        Stdout::Closed => {
            // The reading end is closed before the child starts: its first write fails.
            let (reader, writer) = std::io::pipe().expect("a pipe");
            drop(reader);
            command.stdout(writer)
        }
    };
    let mut child = command.spawn().expect("sh runs");
    let out_reader = child.stdout.take().map(|mut pipe| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = pipe.read_to_string(&mut s);
            s
        })
    });
    let mut err_pipe = child.stderr.take().unwrap();
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let (status, timed_out) = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break (Some(status), false);
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Outcome {
        code: status.and_then(|s| s.code()),
        stdout: out_reader.map(|r| r.join().unwrap()).unwrap_or_default(),
        stderr: err_reader.join().unwrap(),
        timed_out,
    }
}

pub(crate) fn describe(what: &str, o: &Outcome) -> String {
    format!(
        "{what}: code {:?}, timed out {}\nstderr: {}\nstdout (start): {}",
        o.code,
        o.timed_out,
        o.stderr,
        o.stdout.chars().take(400).collect::<String>()
    )
}

/// Exit 2, one `error:` line that names `field`, no panic, nothing at `out`.
pub(crate) fn assert_refused(what: &str, o: &Outcome, field: &str, out: &Path) {
    let d = describe(what, o);
    assert_eq!(o.code, Some(2), "{d}");
    assert!(!o.stderr.contains("panicked"), "{d}");
    let errors: Vec<&str> = o
        .stderr
        .lines()
        .filter(|l| l.starts_with("error:"))
        .collect();
    assert_eq!(errors.len(), 1, "{d}");
    assert!(errors[0].contains(field), "{d}: must name {field}");
    assert!(!out.exists(), "{d}: left {} behind", out.display());
}

/// Finished in time and memory with a verdict (0 all checks pass, 1 a check failed).
pub(crate) fn assert_ran(what: &str, o: &Outcome) {
    let d = describe(what, o);
    assert!(matches!(o.code, Some(0 | 1)), "{d}");
    assert!(!o.stderr.contains("panicked"), "{d}");
}

/// Segments protocol: holds of `hold_s` seconds each, one accelerometer at `rate_hz`.
pub(crate) fn holds(hold_s: &[&str], rate_hz: &str, extra: &str) -> String {
    let mut s =
        String::from("[scenario]\nname = \"limits\"\nseed = 3\n\n[arm]\nprotocol = \"segments\"\n");
    for (i, d) in hold_s.iter().enumerate() {
        s.push_str(&format!(
            "\n[[arm.segments]]\nkind = \"hold\"\nduration_s = {d}\nphi_deg = {}\ntheta_deg = 0.0\n",
            10 * i
        ));
    }
    s.push_str(&format!(
        "\n[accelerometer]\nrange_g = 2.0\nbits = 12\nrate_hz = {rate_hz}\n{extra}\n"
    ));
    s
}

pub(crate) fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}
