//! `relievo sweep --slurm --submit` against a real Slurm: the test starts `munged`,
//! `slurmctld` and `slurmd` on this host from a generated `slurm.conf` in a temp folder,
//! submits a small sweep (2 × 2 points × 2 inputs) as a job array over a shared cache, waits
//! (bounded), merges the shards with `--collect`, checks the results equal a local run's, and
//! that a resubmission computes nothing; then stops the daemons it started, by pid.
//!
//! Needs Debian's `slurm-wlm` and `munge` (`.ci/run` installs them) and root; where they are
//! missing the test says so and passes, except under `CI=true`, where it fails.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_relievo");

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn on_path(name: &str) -> Option<PathBuf> {
    let dirs = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&dirs)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|f| f.is_file())
}

/// Daemons this test started, stopped by pid when it ends, however it ends.
struct Daemons(Vec<Child>);
impl Drop for Daemons {
    fn drop(&mut self) {
        for c in self.0.iter_mut().rev() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn free_port() -> u16 {
    TcpListener::bind(("127.0.0.1", 0))
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn hostname() -> String {
    let o = Command::new("hostname").arg("-s").output().unwrap();
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

fn spawn(cmd: &Path, args: &[&str], log: &Path, conf: &Path) -> Child {
    Command::new(cmd)
        .args(args)
        .env("SLURM_CONF", conf)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(log).unwrap())
        .stderr(std::fs::File::create(log.with_extension("err")).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("{}: {e}", cmd.display()))
}

fn wait_until(what: &str, limit: Duration, mut f: impl FnMut() -> bool, logs: &Path) {
    let t = Instant::now();
    while !f() {
        if t.elapsed() > limit {
            let mut s = String::new();
            for e in std::fs::read_dir(logs).unwrap().flatten() {
                let p = e.path();
                if p.extension()
                    .is_some_and(|x| x == "log" || x == "err" || x == "out")
                {
                    s.push_str(&format!(
                        "--- {}\n{}\n",
                        p.display(),
                        std::fs::read_to_string(&p).unwrap_or_default()
                    ));
                }
            }
            panic!("timed out waiting for {what}\n{s}");
        }
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// Starts munged, slurmctld and slurmd in `dir`; returns them and the slurm.conf.
fn start_slurm(dir: &Path) -> (Daemons, PathBuf) {
    use std::os::unix::fs::PermissionsExt;
    let host = hostname();
    for d in ["state", "spool", "munge"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    let key = dir.join("munge/munge.key");
    let mut bytes = vec![0u8; 1024];
    let seed = blake3::hash(format!("{:?}{}", Instant::now(), std::process::id()).as_bytes());
    let mut x = blake3::Hasher::new_keyed(seed.as_bytes()).finalize_xof();
    x.fill(&mut bytes);
    std::fs::write(&key, &bytes).unwrap();
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o400)).unwrap();
    std::fs::set_permissions(dir.join("munge"), std::fs::Permissions::from_mode(0o700)).unwrap();
    let socket = dir.join("munge/munge.sock");
    let conf = dir.join("slurm.conf");
    let d = dir.display();
    let text = format!(
        "ClusterName=relievotest\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
         AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={sock}\n\
         SlurmctldPort={p1}\nSlurmdPort={p2}\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
         SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
         SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
         ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n\
         SchedulerType=sched/backfill\nMpiDefault=none\nReturnToService=2\nJobCompType=jobcomp/none\n\
         AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
         NodeName={host} CPUs=2 State=UNKNOWN\nPartitionName=relievo Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
        sock = socket.display(),
        p1 = free_port(),
        p2 = free_port(),
    );
    std::fs::write(&conf, text).unwrap();
    let mut daemons = Daemons(Vec::new());
    let k = format!("--key-file={}", key.display());
    let s = format!("--socket={}", socket.display());
    let pid = format!("--pid-file={}/munged.pid", dir.join("munge").display());
    let log = format!("--log-file={}/munged.log", dir.join("munge").display());
    let seedf = format!("--seed-file={}/munged.seed", dir.join("munge").display());
    daemons.0.push(spawn(
        &on_path("munged").unwrap(),
        &["-F", "-f", &k, &s, &pid, &log, &seedf],
        &dir.join("munged.out"),
        &conf,
    ));
    wait_until("munged", Duration::from_secs(20), || socket.exists(), dir);
    let c = conf.to_string_lossy().into_owned();
    daemons.0.push(spawn(
        &on_path("slurmctld").unwrap(),
        &["-D", "-f", &c],
        &dir.join("slurmctld.out"),
        &conf,
    ));
    daemons.0.push(spawn(
        &on_path("slurmd").unwrap(),
        &["-D", "-f", &c],
        &dir.join("slurmd.out"),
        &conf,
    ));
    wait_until(
        "the node to be idle",
        Duration::from_secs(60),
        || {
            Command::new("sinfo")
                .args(["-h", "-o", "%t"])
                .env("SLURM_CONF", &conf)
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        },
        dir,
    );
    (daemons, conf)
}

/// The sweep: graphs/baseline.ron on two stroke benchmark samples, k × min_area.
fn sweep_file(dir: &Path) -> PathBuf {
    let sets = dir.join("sets");
    let text = format!(
        r#"Sweep(
    graphs: [Graph(name: "baseline", file: "{graphs}/baseline.ron")],
    prepare: StrokeBench(dir: "{sets}", count: 1, size: 64, sets: ["calligraphy_distinct", "painted_distinct"]),
    inputs: [Samples(samples: ["{sets}/*_64/sample_*"], set: {{"painting.path": "painting.png", "truth.dir": "truth"}})],
    axes: [List(set: "strokes.k", values: [4, 6]), List(set: "strokes.min_area", values: [0.0003, 0.001])],
    add: {{
        "truth": (kind: "strokes.load", params: (dir: "truth")),
        "score": (kind: "metrics.strokes", params: (regions: Amodal), inputs: {{"pred": "strokes.strokes", "truth": "truth.strokes"}}),
    }},
    collect: [Json(node: "score", port: "metrics", fields: ["mean_iou", "f1_at_05", "n_pred"])],
)"#,
        graphs = repo().join("graphs").display(),
        sets = sets.display(),
    );
    let p = dir.join("slurm_sweep.ron");
    std::fs::write(&p, text).unwrap();
    p
}

fn relievo(args: &[&str], paths: &[&Path], conf: &Path) -> String {
    let o = Command::new(BIN)
        .args(args)
        .args(paths)
        .env("SLURM_CONF", conf)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "relievo {args:?} {paths:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// (run, metrics) of every row.
fn figures(out: &Path) -> Vec<(String, serde_json::Value)> {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["run"].as_str().unwrap().to_string(), r["metrics"].clone()))
        .collect()
}

fn computed_in_new_records(dir: &Path, old: &[PathBuf]) -> (usize, Vec<PathBuf>) {
    let mut computed = 0;
    let mut all = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "json") {
            if !old.contains(&p) {
                let r: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
                computed += r["nodes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|n| n["status"] == "computed")
                    .count();
            }
            all.push(p);
        }
    }
    (computed, all)
}

fn wait_for_array(job: &str, conf: &Path, dir: &Path) {
    wait_until(
        &format!("job array {job}"),
        Duration::from_secs(240),
        || {
            Command::new("squeue")
                .args(["-h", "-j", job])
                .env("SLURM_CONF", conf)
                .output()
                .is_ok_and(|o| {
                    o.status.success() && String::from_utf8_lossy(&o.stdout).trim().is_empty()
                })
        },
        dir,
    );
}

#[test]
fn job_array_results_equal_a_local_run_and_resubmission_computes_nothing() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let missing: Vec<&str> = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo"]
        .into_iter()
        .filter(|b| on_path(b).is_none())
        .collect();
    if !missing.is_empty() {
        assert!(
            !ci,
            "CI=true but {} missing (apt slurm-wlm munge)",
            missing.join(", ")
        );
        eprintln!(
            "skipped: {} missing (apt-get install slurm-wlm munge)",
            missing.join(", ")
        );
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path());

    // The local run, for comparison (its own cache).
    let local = tmp.path().join("local");
    let none = tmp.path().join("no-slurm.conf");
    relievo(
        &["sweep", "-q", "--out"],
        &[
            &local,
            Path::new("--cache"),
            &tmp.path().join("local-cache"),
            &file,
        ],
        &none,
    );
    let want = figures(&local);
    assert_eq!(want.len(), 8, "2 × 2 points × 2 inputs");

    let slurm_dir = tmp.path().join("slurm");
    std::fs::create_dir_all(&slurm_dir).unwrap();
    let (daemons, conf) = start_slurm(&slurm_dir);
    let out = tmp.path().join("cluster");
    let cache = tmp.path().join("shared-cache");
    let submit = |max: &str| -> String {
        let stdout = relievo(
            &[
                "sweep",
                "--slurm",
                "--submit",
                "--partition",
                "relievo",
                "--max-parallel",
                max,
                "--tasks",
                "4",
                "--out",
            ],
            &[&out, Path::new("--cache"), &cache, &file],
            &conf,
        );
        stdout
            .trim()
            .lines()
            .last()
            .unwrap_or("")
            .trim()
            .to_string()
    };
    let job = submit("2");
    assert!(
        job.chars().all(|c| c.is_ascii_digit()) && !job.is_empty(),
        "job id `{job}`"
    );
    let script = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-3%2")
            && script.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\""),
        "{script}"
    );
    assert!(script.contains("#SBATCH --partition=relievo"), "{script}");
    wait_for_array(&job, &conf, &slurm_dir);
    relievo(&["sweep", "--collect", "--out"], &[&out, &file], &conf);
    let got = figures(&out);
    assert_eq!(got, want, "the array's results differ from the local run's");
    let (computed, records) = computed_in_new_records(&out.join("runs"), &[]);
    assert_eq!(records.len(), 8, "one record per run across the 4 tasks");
    assert!(computed > 0);

    // Resubmitted: every task finds everything in the shared cache.
    let job2 = submit("4");
    wait_for_array(&job2, &conf, &slurm_dir);
    let (again, new) = computed_in_new_records(&out.join("runs"), &records);
    assert_eq!(new.len(), 16, "the second array wrote 8 more records");
    assert_eq!(again, 0, "the resubmission computed {again} nodes");
    relievo(&["sweep", "--collect", "--out"], &[&out, &file], &conf);
    assert_eq!(figures(&out), want);
    drop(daemons);
}
