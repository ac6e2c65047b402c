//! Helpers shared by the integration tests: Python virtual environments from PyPI and paths.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The built `obstacle_forecaster` binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_obstacle_forecaster"))
}

/// The PyPI packages of the rclpy / Cyclone DDS interop peers (venv `ros-jazzy-peers`).
#[allow(dead_code)] // not every test binary that includes this module starts the peers
pub const INTEROP_PEERS: &[&str] = &[
    "ros-jazzy-rclpy==7.1.6",
    "ros-jazzy-geometry-msgs==5.3.6",
    "ros-jazzy-nav-msgs==5.3.6",
    "ros-jazzy-visualization-msgs==5.3.6",
    "ros-jazzy-rmw-fastrtps-cpp==8.4.3",
    "cyclonedds==11.0.1",
];

/// The PyPI packages of the live-check peers (venv `ros-jazzy-live`: tests/interop/live_checks.py
/// and dynamic_checks.py).
pub const LIVE_PEERS: &[&str] = &[
    "ros-jazzy-rclpy==7.1.6",
    "ros-jazzy-geometry-msgs==5.3.6",
    "ros-jazzy-nav-msgs==5.3.6",
    "ros-jazzy-diagnostic-msgs==5.3.6",
    "ros-jazzy-rosgraph-msgs==2.0.3",
    "ros-jazzy-rmw-fastrtps-cpp==8.4.3",
    "mcap==1.6.0",
];

/// Runs case `case` of the peer script `tests/interop/<script>` (live_checks.py's command line)
/// in a loopback-only namespace, bounded to 120 s; returns its JSON result and the work
/// directory (node logs `node_<name>.log`). Panics when the run fails or times out.
pub fn run_live_case(script: &str, case: &str) -> (serde_json::Value, tempfile::TempDir) {
    require_netns_tools();
    let python = venv("ros-jazzy-live", LIVE_PEERS);
    let work = tempdir();
    let w = work.path();
    let out = w.join("result.json");
    let cmd = format!(
        "ip link set lo up; exec {py} {dir}/{script} --case {case} --node {bin} --work {w} --out {out} --timeout 90",
        py = python.display(),
        dir = repo().join("tests/interop").display(),
        bin = bin().display(),
        w = w.display(),
        out = out.display(),
    );
    let status = run_in_netns(&cmd, Duration::from_secs(150));
    let logs: String = std::fs::read_dir(w)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".log"))
        .map(|e| {
            let text = std::fs::read_to_string(e.path()).unwrap_or_default();
            let mut cut = text.len().saturating_sub(3000);
            while !text.is_char_boundary(cut) {
                cut += 1;
            }
            let tail = &text[cut..];
            format!("--- {}:\n{tail}\n", e.file_name().to_string_lossy())
        })
        .collect();
    assert!(
        status.is_some_and(|s| s.success()),
        "{script} {case}: live run failed or timed out: {status:?}\n{logs}"
    );
    let v = serde_json::from_str(&std::fs::read_to_string(&out).expect("result.json"))
        .expect("peer JSON");
    (v, work)
}

/// A Python virtual environment under `target/test-venvs/<name>` holding `packages` (pip
/// requirement strings), created once and reused; creation is serialized by a file lock so
/// parallel tests never build the same venv twice. Returns the venv's `python`.
///
/// Panics (failing the test) with pip's output when the install fails: tests need real
/// packages from PyPI, never mocks of them.
pub fn venv(name: &str, packages: &[&str]) -> PathBuf {
    let root = repo().join("target").join("test-venvs");
    std::fs::create_dir_all(&root).expect("create target/test-venvs");
    let lock = std::fs::File::create(root.join(format!("{name}.lock"))).expect("lock file");
    lock.lock().expect("lock venv");
    let dir = root.join(name);
    let python = dir.join("bin").join("python");
    let stamp = dir.join(".installed");
    let want = packages.join("\n");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(want.as_str()) {
        let _ = std::fs::remove_dir_all(&dir);
        run_ok(
            Command::new("python3").args(["-m", "venv"]).arg(&dir),
            "python3 -m venv",
        );
        run_ok(
            Command::new(&python)
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--disable-pip-version-check",
                ])
                .args(packages),
            "pip install",
        );
        std::fs::write(&stamp, &want).expect("write venv stamp");
    }
    python
}

/// The interface package msg_schemas/ built by colcon + rosidl from the ROS 2 Jazzy wheels
/// (`scripts/build_msgs.sh target/rosidl`, cached; `.ci/run` builds it before the tests).
pub struct RosidlBuild {
    /// The build's output directory (`target/rosidl`).
    pub dir: PathBuf,
    /// Sourcing it puts rclpy and the generated `obstacle_forecaster_msgs` on the paths.
    pub env_sh: PathBuf,
    /// The venv's python (rclpy, the message packages, rosidl, colcon).
    pub python: PathBuf,
}

impl RosidlBuild {
    /// rosidl's type description (with the RIHS01 hashes) of `obstacle_forecaster_msgs/msg/<ty>`.
    pub fn type_description(&self, ty: &str) -> PathBuf {
        self.dir.join(format!(
            "build/obstacle_forecaster_msgs/rosidl_generator_type_description/obstacle_forecaster_msgs/msg/{ty}.json"
        ))
    }

    /// A shell command line that runs `cmd` with the build's environment.
    pub fn shell(&self, cmd: &str) -> String {
        format!(". {}; exec {cmd}", self.env_sh.display())
    }
}

/// Builds (or finds built) msg_schemas/ with rosidl; panics with the build's output on failure.
pub fn rosidl_msgs() -> RosidlBuild {
    let dir = repo().join("target").join("rosidl");
    let out = run_ok(
        Command::new("bash")
            .arg(repo().join("scripts/build_msgs.sh"))
            .arg(&dir),
        "scripts/build_msgs.sh",
    );
    let env_sh = PathBuf::from(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .last()
            .expect("build_msgs.sh prints env.sh")
            .trim(),
    );
    assert!(env_sh.exists(), "{}", env_sh.display());
    RosidlBuild {
        python: dir.join("venv/bin/python"),
        dir,
        env_sh,
    }
}

/// Runs a command, panicking with its output when it fails.
pub fn run_ok(cmd: &mut Command, what: &str) -> std::process::Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    if !out.status.success() {
        panic!(
            "{what} failed ({}):\nstdout:\n{}\nstderr:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

/// A fixture file under `tests/fixtures`.
pub fn fixture(rel: &str) -> PathBuf {
    repo().join("tests").join("fixtures").join(rel)
}

/// A fresh temporary directory (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

/// True when `p` exists.
pub fn exists(p: &Path) -> bool {
    p.exists()
}

/// Panics unless `unshare` and `ip` are on PATH (the live DDS tests run in a loopback-only
/// network namespace: root, util-linux and iproute2).
pub fn require_netns_tools() {
    for tool in ["unshare", "ip"] {
        let ok = Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            ok,
            "`{tool}` is needed for this test (run as root with util-linux and iproute2)"
        );
    }
}

/// Runs `script` with bash in a new network namespace (`unshare -n`; the script brings up
/// `lo`) and waits at most `timeout`; then stops the namespace's process by PID (SIGTERM, and
/// SIGKILL 3 s later). Returns its exit status, `None` on timeout.
pub fn run_in_netns(script: &str, timeout: Duration) -> Option<ExitStatus> {
    let mut child = Command::new("unshare")
        .args(["-n", "bash", "-c", script])
        .stdin(Stdio::null())
        .spawn()
        .expect("start unshare");
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return Some(s);
        }
        if Instant::now() > deadline {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            std::thread::sleep(Duration::from_secs(3));
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}
