# Sourced by the real-recording examples (real_recording.sh, real_px4_recording.sh): picks
# the imubench binary (IMUBENCH, default target/release/imubench, or `imubench` on the
# PATH), makes and enters the working directory (the script's first argument, default a new
# temporary directory), and defines `run`, which echoes an imubench command and runs it.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ -z "${IMUBENCH:-}" ]]; then
  if [[ -x "$here/target/release/imubench" ]]; then
    IMUBENCH="$here/target/release/imubench"
  else
    IMUBENCH="imubench"
  fi
fi
work="${1:-$(mktemp -d)}"
mkdir -p "$work"
cd "$work"
echo "working in $work"

run() {
  echo
  echo "\$ imubench $*"
  "$IMUBENCH" "$@"
}
