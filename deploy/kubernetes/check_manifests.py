"""What the schema check (kubernetes-validate --strict) cannot see in sweep-job.yaml and
merge-job.yaml, then their commands run for real without a cluster.

1. Consistency: an Indexed Job whose shard count after `/` equals `completions`, shards
   numbered `JOB_COMPLETION_INDEX + 1`, restartPolicy Never, the `--out` prefix on the
   mounted volume, and a merge Job reading that prefix from the same claim.
2. With `--run IMUBENCH SCENARIOS_DIR`: each index's shell command as the pod would run
   it (Kubernetes' `$$` -> `$` expansion applied, `/bin/sh -c` with JOB_COMPLETION_INDEX
   set), then the merge Job's, with the volume and the scenarios mapped to local
   directories and the trial count cut to --trials; the merged directory must equal the
   unsharded run byte for byte.

What stays unchecked: the image, scheduling, and the volume's sharing across pods, which
need a cluster. Exit 0 when everything holds, 1 otherwise."""

import argparse
import filecmp
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent


def fail(why: str) -> None:
    print(f"check_manifests: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def only_container(job: dict, name: str) -> dict:
    pod = job["spec"]["template"]["spec"]
    if pod.get("restartPolicy") != "Never":
        fail(f"{name}: restartPolicy must be Never (a retry is a new pod that resumes)")
    containers = pod["containers"]
    if len(containers) != 1:
        fail(f"{name}: expected one container")
    c = containers[0]
    if c.get("command") != ["/bin/sh", "-c"] or len(c.get("args", [])) != 1:
        fail(f"{name}: expected command /bin/sh -c and one args string")
    return c


def claim_of(job: dict, container: dict, name: str) -> tuple[str, str]:
    """(mount path, claim name) of the container's one volume."""
    mounts = container.get("volumeMounts", [])
    if len(mounts) != 1:
        fail(f"{name}: expected one volume mount")
    vols = {v["name"]: v for v in job["spec"]["template"]["spec"]["volumes"]}
    vol = vols.get(mounts[0]["name"])
    if vol is None or "persistentVolumeClaim" not in vol:
        fail(f"{name}: the mount must name a persistentVolumeClaim volume")
    return mounts[0]["mountPath"], vol["persistentVolumeClaim"]["claimName"]


def kubernetes_expand(text: str, env: dict) -> str:
    """Kubernetes' expansion of command and args: `$(VAR)` from the container's env,
    `$$` -> `$`, anything else left as written."""
    return re.sub(
        r"\$\$|\$\(([A-Za-z_][A-Za-z0-9_]*)\)",
        lambda m: "$" if m.group(0) == "$$" else env.get(m.group(1), m.group(0)),
        text,
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--run", nargs=2, metavar=("IMUBENCH", "SCENARIOS_DIR"))
    p.add_argument("--trials", type=int, default=16)
    a = p.parse_args()

    sweep = yaml.safe_load((HERE / "sweep-job.yaml").read_text())
    merge = yaml.safe_load((HERE / "merge-job.yaml").read_text())
    spec = sweep["spec"]
    if spec.get("completionMode") != "Indexed":
        fail("sweep-job: completionMode must be Indexed (JOB_COMPLETION_INDEX)")
    sc = only_container(sweep, "sweep-job")
    mc = only_container(merge, "merge-job")
    cmd, merge_cmd = sc["args"][0], mc["args"][0]
    m = re.search(r"--shard \$\$\(\(JOB_COMPLETION_INDEX \+ 1\)\)/(\d+)", cmd)
    if m is None:
        fail("sweep-job: the command must pass --shard $$((JOB_COMPLETION_INDEX + 1))/N")
    shards = int(m.group(1))
    if shards != spec["completions"]:
        fail(f"sweep-job: {shards} shards but {spec['completions']} completions")
    out = re.search(r"--out (\S+)-\$JOB_COMPLETION_INDEX\b", cmd)
    if out is None:
        fail("sweep-job: --out must end in -$JOB_COMPLETION_INDEX (one directory per shard)")
    mount, claim = claim_of(sweep, sc, "sweep-job")
    mmount, mclaim = claim_of(merge, mc, "merge-job")
    if not out.group(1).startswith(mount + "/"):
        fail(f"sweep-job: --out {out.group(1)} is not on the volume at {mount}")
    if claim != mclaim or mount != mmount:
        fail("merge-job must mount the sweep's claim at the same path")
    if f"merge {out.group(1)}-* " not in merge_cmd:
        fail(f"merge-job must merge {out.group(1)}-*")
    print(f"check_manifests: consistent ({shards} indexed shards on claim {claim})")

    if not a.run:
        return
    imubench, scenarios = (str(Path(x).resolve()) for x in a.run)
    with tempfile.TemporaryDirectory() as tmp:
        results = Path(tmp) / "results"
        results.mkdir()

        def local(text: str) -> str:
            text = kubernetes_expand(text, {e["name"]: e["value"] for e in sc.get("env", [])})
            text = re.sub(r"--trials \d+", f"--trials {a.trials}", text)
            text = text.replace("/scenarios/", scenarios + "/").replace(mount, str(results))
            return re.sub(r"^imubench ", imubench + " ", text)

        for index in range(shards):
            env = dict(os.environ, JOB_COMPLETION_INDEX=str(index), RAYON_NUM_THREADS="1")
            r = subprocess.run(["/bin/sh", "-c", local(cmd)], env=env)
            if r.returncode != 0:
                fail(f"index {index}: exit {r.returncode}")
        r = subprocess.run(["/bin/sh", "-c", local(merge_cmd) + " --quiet"])
        if r.returncode != 0:
            fail(f"merge: exit {r.returncode}")
        whole = Path(tmp) / "whole"
        scenario = re.search(r"sweep (\S+)", local(cmd)).group(1)
        subprocess.run(
            [imubench, "sweep", scenario, "--trials", str(a.trials), "--quiet", "--out", str(whole)],
            check=True,
        )
        merged = results / "sweep-whatif-bits"
        names = sorted(str(f.relative_to(whole)) for f in whole.rglob("*") if f.is_file())
        got = sorted(str(f.relative_to(merged)) for f in merged.rglob("*") if f.is_file())
        if names != got:
            fail(f"merged files {got} != unsharded {names}")
        for n in names:
            if not filecmp.cmp(whole / n, merged / n, shallow=False):
                fail(f"{n} differs from the unsharded run")
        print(
            f"check_manifests: {shards} pods' commands + merge equal the unsharded run "
            f"({len(names)} files, {a.trials} trials)"
        )


if __name__ == "__main__":
    main()
